"""The trace viewer in Debian's headless chromium (Playwright): a recorded run and a live one.

The expected statuses and reasons are read from the trace file itself (what the page must
show), and the tree's own definition fixes which node fails and after how many ticks.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from live_job import LAST_TICK, LIVE_TREE
from playwright.sync_api import Page, expect
from project import ROOT

from crux.trace import read_table
from crux.viewer.server import ViewerServer

CRUX = [str(Path(sys.executable).with_name("crux"))]  # the installed entry point
DEMO_FAILING = "pick_insert/insert/seat_and_confirm/seat/learned_insert/insert_policy"


def crux_env() -> dict[str, str]:
    return {**os.environ, "MUJOCO_GL": "egl", "COLUMNS": "160"}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`crux run` of the demo tree in the simulated LEGO cell: its trace file."""
    runs = tmp_path_factory.mktemp("runs")
    done = subprocess.run(
        [*CRUX, "run", str(ROOT / "trees/demo.yaml"), "--task", "lego_stack", "--fast"]
        + ["--runs", str(runs)],
        cwd=ROOT,
        env=crux_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    match = re.search(r"^trace: (\S+)", done.stdout, re.M)
    assert match, done.stdout
    return Path(match.group(1))


def status_at(changes: list[dict], path: str, tick: int) -> dict | None:
    """The trace's last status change of `path` at or before `tick`."""
    mine = [c for c in changes if c["path"] == path and c["tick"] <= tick]
    return mine[-1] if mine else None


def scrub_to(page: Page, tick: int) -> None:
    """Keyboard on the range input, as a user would: Home, then one step per tick."""
    slider = page.locator("#scrubber")
    slider.focus()
    page.keyboard.press("Home")
    for _ in range(tick):
        page.keyboard.press("ArrowRight")
    expect(page.locator("#tick-label")).to_contain_text(f"tick {tick} /")


def test_replay_scrub_and_click_failing_node(recorded: Path, page: Page) -> None:
    changes = read_table(recorded, "status_changes")
    failure = next(c for c in changes if c["path"] == DEMO_FAILING and c["new"] == "FAILURE")
    before = status_at(changes, DEMO_FAILING, failure["tick"] - 1)
    assert before is not None and before["new"] == "RUNNING"  # the demo leaf runs 6 ticks first
    server = ViewerServer(recorded)
    server.start()
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    try:
        page.goto(server.url)
        node = page.locator(f'#tree .node[data-path="{DEMO_FAILING}"]')
        expect(node).to_have_count(1)
        scrub_to(page, failure["tick"])
        expect(node).to_have_attribute("data-status", "FAILURE")
        node.click()
        expect(page.locator("#detail-path")).to_have_text(DEMO_FAILING)
        expect(page.locator("#detail-status")).to_have_text("FAILURE")
        expect(page.locator("#detail-reason")).to_have_text(failure["feedback"])
        expect(page.locator("#detail-failures li")).to_have_count(1)
        marks = page.locator(".failure-mark")
        expect(marks).to_have_count(1)
        assert DEMO_FAILING in (marks.first.get_attribute("title") or "")
        page.locator("#tree").scroll_into_view_if_needed()
        # Kept for a look after the run (build/ is ignored).
        os.makedirs(ROOT / "build", exist_ok=True)
        page.screenshot(path=str(ROOT / "build/viewer.png"), full_page=True)
        page.locator("#scrubber").focus()
        page.keyboard.press("ArrowLeft")  # one tick earlier the trace has it RUNNING
        expect(page.locator("#detail-status")).to_have_text(before["new"])
        expect(page.locator("#detail-feedback")).to_have_text(before["feedback"])
        # collapsed at the failure's tick, the subtree says it hides a FAILURE
        page.keyboard.press("ArrowRight")
        page.locator('#tree .toggle[data-path="pick_insert/insert"]').click()
        expect(node).to_have_count(0)
        insert = page.locator('#tree .node[data-path="pick_insert/insert"]')
        expect(insert).to_have_class(re.compile(r"\bcollapsed\b.*\bhides-failure\b"))
        page.locator("#scrubber").focus()
        page.keyboard.press("ArrowLeft")  # one tick earlier nothing it hides has failed
        expect(insert).not_to_have_class(re.compile(r"\bhides-failure\b"))
        ft = page.locator("#plot-ft polyline")
        expect(ft).to_have_count(6)  # the sim robot's F/T columns, one line per axis
        # the dataflow of a node: an arc from each writer of a key it read (set_1, set_2 wrote
        # gripper_closed), one to each reader of a key it wrote (holding, still_holding, q_success);
        # the tree opened folded to fit its pane, the failure's path open
        page.locator("#expand-all").click()
        page.locator('#tree .node[data-path="pick_insert/grasp/holding"]').click()
        expect(page.locator("#tree path.flow.in")).to_have_count(2)
        expect(page.locator("#tree path.flow.out")).to_have_count(0)
        page.locator('#tree .node[data-path="pick_insert/grasp/set_2"]').click()
        expect(page.locator("#tree path.flow.out")).to_have_count(3)
    finally:
        server.shutdown()
        server.server_close()
    assert requests and all(u.startswith(server.url) for u in requests), requests


def test_live_run_updates_and_shows_failure(tmp_path: Path, page: Page) -> None:
    tree = tmp_path / "live.yaml"
    tree.write_text(LIVE_TREE)
    proc = subprocess.Popen(
        [*CRUX, "run", str(tree), "--live", "--runs", str(tmp_path / "runs")],
        cwd=tmp_path,
        env=crux_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        match = re.match(r"live viewer: (http://127\.0\.0\.1:\d+/)", line)
        assert match, line
        page.goto(match.group(1))
        expect(page.locator("#live")).to_be_visible()
        label = page.locator("#tick-label")
        expect(label).to_have_text(re.compile(r"tick \d+ / \d+"), timeout=10_000)
        first = int(re.search(r"/ (\d+)", label.inner_text()).group(1))
        # the leaf is FAILURE for one tick only (the fallback resets it): find it by its mark
        mark = page.locator(".failure-mark")
        expect(mark).to_have_count(1, timeout=15_000)
        mark.click()
        node = page.locator('#tree .node[data-path="job/seat/insert_policy"]')
        expect(node).to_have_attribute("data-status", "FAILURE")
        node.click()
        expect(page.locator("#detail-status")).to_have_text("FAILURE")
        shown_reason = page.locator("#detail-reason").inner_text()
        shown_tick = int(re.search(r"tick (\d+) /", label.inner_text()).group(1))
        # push_down runs 35 more ticks after the failure: the page keeps receiving them
        expect(label).to_contain_text(f"/ {LAST_TICK} ", timeout=15_000)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0
    assert first < LAST_TICK
    trace = Path(re.search(r"^trace: (\S+)", out, re.M).group(1))
    changes = read_table(trace, "status_changes")
    failure = next(
        c for c in changes if c["path"] == "job/seat/insert_policy" and c["new"] == "FAILURE"
    )
    assert shown_reason == failure["feedback"]
    assert failure["tick"] == shown_tick == 15 + 10  # approach ends at tick 15, then 10 ticks
