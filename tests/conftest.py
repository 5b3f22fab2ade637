"""Set-up shared by every test: headless MuJoCo rendering, and for the viewer tests Debian's
headless chromium through Playwright (never a browser of Playwright's own), with the flags that
keep it off the closed network; and the grouping that lets `make test` run the suite on two
pytest-xdist workers (`-n 2 --dist loadgroup`).

pytest imports this file before any test module, so MUJOCO_GL is set before anything imports
mujoco (it picks its GL backend on import); the test modules need no set-up of their own."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
from playwright.sync_api import Browser, Page, sync_playwright

os.environ.setdefault("MUJOCO_GL", "egl")  # none of the imports above loads mujoco

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        yield b
        b.close()


@pytest.fixture()
def page(browser: Browser) -> Iterator[Page]:
    """A fresh page (its own context) at 1500 x 900."""
    context = browser.new_context(viewport={"width": 1500, "height": 900})
    pg = context.new_page()
    yield pg
    context.close()


def pytest_configure(config: pytest.Config) -> None:
    # Registered here, not in pyproject.toml: a test marker is no dependency, and the lock
    # follows pyproject.toml.
    config.addinivalue_line(
        "markers",
        "live_loop: a 1 kHz loop against a live protocol server or the wall clock; `make test` "
        "runs these first, on their own, so the other worker's load cannot make them miss cycles",
    )


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Under xdist, keep each test file on one worker (its module-scoped fixtures, a rendered
    cell or a started server, are built once), unless the file names a group of its own:
    the files that start a Ray cluster share `xdist_group("ray")`, so two never run at once."""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.path.as_posix()))
