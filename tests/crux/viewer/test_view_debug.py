"""Breakpoints and stepping: `crux run --live --break PATH` paused, stepped, edited and
continued from the live page in Debian's headless chromium, and the debug endpoint's guards."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import urllib.error
import urllib.request
from pathlib import Path

from live_job import LAST_TICK, LIVE_TREE
from playwright.sync_api import Page, expect

CRUX = str(Path(sys.executable).with_name("crux"))


def post(url: str, body: bytes, headers: dict[str, str]) -> int:
    request = urllib.request.Request(url + "api/debug", body, headers, method="POST")
    try:
        with urllib.request.urlopen(request, timeout=10) as r:
            return r.status
    except urllib.error.HTTPError as err:
        return err.code


def test_breakpoint_pauses_steps_and_continues_to_the_end(tmp_path: Path, page: Page) -> None:
    (tmp_path / "job.yaml").write_text(LIVE_TREE)
    proc = subprocess.Popen(
        [CRUX, "run", "job.yaml", "--fast", "--live", "--break", "job/seat"],
        cwd=tmp_path,
        env={**os.environ, "COLUMNS": "160"},
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        assert proc.stdout is not None
        match = re.match(r"live viewer: (http://127\.0\.0\.1:\d+/)", proc.stdout.readline())
        assert match
        url = match.group(1)
        page.goto(url)
        paused, label = page.locator("#paused"), page.locator("#tick-label")
        # approach ran ticks 0-14; in tick 15 the sequence is about to tick seat
        expect(paused).to_have_text("paused before job/seat in tick 15", timeout=15_000)
        expect(label).to_contain_text("tick 14 / 14")
        seat = page.locator('#tree .node[data-path="job/seat"]')
        expect(seat).to_have_class(re.compile(r"\bbreakpoint\b.*\bpaused-here\b"))
        # a page on another site, or a form, cannot drive it; neither does a bad command
        action = json.dumps({"action": "continue"}).encode()
        evil = {"Content-Type": "application/json", "Origin": "http://evil.example"}
        assert post(url, action, evil) == 403
        assert post(url, action, {"Content-Type": "text/plain"}) == 403
        assert (
            post(
                url, b'{"action": "add", "path": "job/nope"}', {"Content-Type": "application/json"}
            )
            == 400
        )
        page.wait_for_timeout(600)  # paused: no tick, the clock stands
        expect(paused).to_have_text("paused before job/seat in tick 15")
        expect(label).to_contain_text("tick 14 / 14")
        seat.click()
        page.locator("#toggle-break").click()  # remove it
        expect(page.locator("#toggle-break")).to_have_text("add breakpoint")
        page.locator('#tree .node[data-path="job/seat/push_down"]').click()
        page.locator("#toggle-break").click()
        expect(page.locator("#toggle-break")).to_have_text("remove breakpoint")
        page.locator("#step").click()  # the rest of tick 15, then before the root of 16
        expect(paused).to_have_text("paused before job in tick 16", timeout=10_000)
        expect(label).to_contain_text("tick 15 / 15")
        page.locator("#continue").click()  # insert_policy fails in tick 25: push_down ticks
        expect(paused).to_have_text("paused before job/seat/push_down in tick 25", timeout=10_000)
        page.locator("#toggle-break").click()
        page.locator("#continue").click()
        expect(label).to_contain_text(f"tick {LAST_TICK} / {LAST_TICK}", timeout=15_000)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0


def test_break_names_a_node_of_the_tree_and_needs_live(tmp_path: Path) -> None:
    (tmp_path / "job.yaml").write_text(LIVE_TREE)
    for extra, said in [
        (["--live", "--break", "job/nope"], "no node job/nope in the tree"),
        (["--break", "job/seat"], "in the --live page"),
    ]:
        done = subprocess.run(
            [CRUX, "run", "job.yaml", "--fast", *extra],
            cwd=tmp_path,
            env={**os.environ, "COLUMNS": "200"},
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert done.returncode == 2, done.stdout
        assert said in done.stderr, done.stderr
