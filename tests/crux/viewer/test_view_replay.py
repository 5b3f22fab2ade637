"""The replay a person can read, in Debian's headless chromium: the biggest shipped tree fitted
to its pane at a readable size, panned, zoomed, collapsed, expanded and searched; the F/T
plot's threshold lines and per-axis toggles; the Q plot's three thresholds; the blackboard at
the selected tick; the wrist frame and the trial's video in step with the scrubber.

The runs are real: `crux eval --trace --video` of trees/lego_stack.yaml (the learned tree, the
largest shipped) for a few ticks, and a robot-free `crux run` whose Q and blackboard writes
the tree fixes. Expected values are read from the trace files.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Locator, Page, expect
from project import ROOT

from crux.trace import read_table
from crux.viewer.server import ViewerServer

CRUX = str(Path(sys.executable).with_name("crux"))
TICKS = 40  # enough for the arm to move (the video's frames differ) and two wrist frames
Q_TREE = """\
tree: q_board
root:
  fallback:
    name: job
    children:
      - sequence:
          name: work
          children:
            - running: {name: warm, ticks: 3}
            - set: {name: low_q, key: q_value, value: 5.0}
            - running: {name: wait, ticks: 3}
            - set: {name: high_q, key: q_value, value: 9.5}
            - running: {name: hold, ticks: 2}
      - q_success: {name: q_check, held: brick, policy: policies/lego_stack}
"""


def crux(*args: str) -> str:
    env = {**os.environ, "MUJOCO_GL": "egl", "COLUMNS": "200"}
    done = subprocess.run(
        [CRUX, *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=240
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.fixture(scope="module")
def learned(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The run folder of one traced, filmed trial of the learned lego_stack tree."""
    out = tmp_path_factory.mktemp("learned") / "run"
    crux("eval", "trees/lego_stack.yaml", "--task", "lego_stack", "--trials", "1",
         "--max-ticks", str(TICKS), "--trace", "--video", "--out", str(out))  # fmt: skip
    return out


@pytest.fixture()
def served(learned: Path) -> Iterator[ViewerServer]:
    server = ViewerServer(learned)
    server.start()
    yield server
    server.shutdown()
    server.server_close()


def scrub_to(page: Page, index: int) -> None:
    page.locator("#scrubber").fill(str(index))  # a range input: sets the value, fires input


def viewport(page: Page) -> tuple[float, float, float]:
    """The tree drawing's translate x, y and scale."""
    transform = page.locator("#tree g.viewport").get_attribute("transform") or ""
    match = re.fullmatch(r"translate\(([-\d.]+),([-\d.]+)\) scale\(([\d.]+)\)", transform)
    assert match, transform
    x, y, k = (float(v) for v in match.groups())
    return x, y, k


def node(page: Page, path: str) -> Locator:
    return page.locator(f'#tree .node[data-path="{path}"]')


def test_the_biggest_tree_fits_readably_pans_zooms_collapses_and_finds(
    served: ViewerServer, learned: Path, page: Page
) -> None:
    nodes = read_table(learned / "trace.sqlite", "nodes")
    paths = [n["path"] for n in nodes]
    assert len(paths) >= 40  # the largest shipped tree
    page.goto(served.url + "replay?trial=0")
    root = node(page, paths[0])
    expect(root).to_be_visible()
    # fitted: every box drawn lies inside the pane, at a scale that keeps 13 px names >= 11 px
    pane = page.locator("#tree").bounding_box()
    assert pane is not None
    drawn = page.locator("#tree .node")
    assert 0 < drawn.count() < len(paths)  # folded to fit; the rest is a toggle away
    for box in (drawn.nth(i).bounding_box() for i in range(drawn.count())):
        assert box is not None
        assert pane["x"] <= box["x"] and box["x"] + box["width"] <= pane["x"] + pane["width"]
        assert pane["y"] <= box["y"] and box["y"] + box["height"] <= pane["y"] + pane["height"]
    fitted = viewport(page)
    name_px = root.locator("text.name").bounding_box()
    assert fitted[2] * 13 >= 11 and name_px is not None and name_px["height"] >= 11

    # collapse an open subtree: its nodes are no longer drawn and its box counts them
    toggle = page.locator('#tree .toggle[data-open="true"]').nth(1)
    parent = toggle.get_attribute("data-path") or ""
    inside = [p for p in paths if p.startswith(parent + "/")]
    expect(node(page, inside[0])).to_be_visible()
    toggle.click()
    for p in inside:
        expect(node(page, p)).to_have_count(0)
    expect(node(page, parent).locator("text.type")).to_contain_text(f"+{len(inside)}")
    page.locator(f'#tree .toggle[data-path="{parent}"]').click()
    expect(node(page, inside[0])).to_be_visible()

    # zoom by the button and by the wheel (about the pointer), pan by dragging the background
    page.locator("#zoom-in").click()
    assert viewport(page)[2] == pytest.approx(fitted[2] * 1.25, abs=2e-3)
    before = viewport(page)
    page.mouse.move(pane["x"] + pane["width"] - 20, pane["y"] + pane["height"] - 20)
    page.mouse.wheel(0, -200)
    expect(page.locator("#tree g.viewport")).not_to_have_attribute("transform", re.compile(
        re.escape(f"scale({before[2]:.3f})")))  # fmt: skip
    zoomed = viewport(page)
    assert zoomed[2] > before[2]
    page.mouse.down()
    page.mouse.move(pane["x"] + pane["width"] - 80, pane["y"] + pane["height"] - 60, steps=5)
    page.mouse.up()
    panned = viewport(page)
    assert panned[0] == pytest.approx(zoomed[0] - 60, abs=1)
    assert panned[1] == pytest.approx(zoomed[1] - 40, abs=1)
    assert panned[2] == zoomed[2]
    page.locator("#fit").click()
    assert viewport(page) == pytest.approx(fitted, abs=0.1)

    # find a node that the fold hid: selected, its ancestors opened, centred, outlined
    hidden = next(p for p in reversed(paths) if node(page, p).count() == 0)
    name = hidden.rsplit("/", 1)[-1]
    page.locator("#find").fill(name)  # the first node of that name in reading order
    target = node(page, next(p for p in paths if p.rsplit("/", 1)[-1] == name))
    expect(target).to_have_class(re.compile(r"\bfound\b"))
    expect(target).to_have_class(re.compile(r"\bselected\b"))
    expect(page.locator("#detail-path")).to_have_text(target.get_attribute("data-path") or "")
    box = target.bounding_box()
    assert box is not None
    assert abs(box["x"] + box["width"] / 2 - (pane["x"] + pane["width"] / 2)) < 30
    assert abs(box["y"] + box["height"] / 2 - (pane["y"] + pane["height"] / 2)) < 30
    expect(page.locator("#find-count")).to_contain_text("1 of ")
    page.locator("#find").fill("no such node")
    expect(page.locator("#find-count")).to_have_text("no node matches")


def test_force_lines_axis_toggles_wrist_frames_and_video_follow_the_scrubber(
    served: ViewerServer, learned: Path, page: Page
) -> None:
    trace = learned / "trace.sqlite"
    meta = {r["key"]: r["value"] for r in read_table(trace, "meta")}
    contact, envelope = float(meta["contact_force_n"]), float(meta["max_force_n"])
    page.goto(served.url + "replay?trial=0")
    ft = page.locator("#plot-ft")
    lines = ft.locator("line.limit.contact")
    expect(lines).to_have_count(2)
    assert {float(lines.nth(i).get_attribute("data-value") or "") for i in range(2)} == {
        contact,
        -contact,
    }
    expect(ft.locator("text.limit-label.contact").first).to_contain_text(f"{contact:g} N")
    limit = ft.locator("line.limit.envelope")
    assert float(limit.get_attribute("data-value") or "") == envelope
    # nothing touches in these ticks: 200 N would squash the readings, so it is noted at the top
    expect(limit).to_have_class(re.compile(r"\boff-scale\b"))
    expect(ft.locator("text.limit-label.envelope")).to_contain_text(f"{envelope:g} N")
    expect(ft.locator("polyline")).to_have_count(6)
    page.locator('#ft-toggles input[data-name="fx"]').uncheck()
    expect(ft.locator("polyline")).to_have_count(5)
    expect(ft.locator('polyline[data-name="fx"]')).to_have_count(0)
    page.locator('#ft-toggles input[data-name="|F|"]').check()
    expect(ft.locator('polyline[data-name="|F|"]')).to_have_count(1)
    page.locator('#ft-toggles input[data-name="envelope"]').uncheck()
    expect(ft.locator("line.limit.envelope")).to_have_count(0)

    # the wrist frame shown is the trace's latest at or before the tick
    frames = sorted((f["tick"], f["file"]) for f in read_table(trace, "frames"))
    assert len(frames) >= 2
    wrist = page.locator("#wrist")
    for tick, file in [(frames[1][0] - 1, frames[0][1]), (frames[1][0], frames[1][1])]:
        scrub_to(page, tick)
        expect(wrist).to_have_attribute("src", re.compile(re.escape(file)))

    # the video (one frame per tick) is at the tick's frame, and the picture moves with it
    video = page.locator("#video")
    expect(video).to_be_visible()
    pictures = []
    for tick in (0, TICKS - 1):
        scrub_to(page, tick)
        expect(video).to_have_attribute("data-tick", str(tick))
        page.wait_for_function("!document.getElementById('video').seeking")
        at = video.evaluate("v => v.currentTime / v.duration")
        assert at == pytest.approx((tick + 0.5) / TICKS, abs=1e-3)
        pictures.append(
            video.evaluate(
                """v => { const c = document.createElement("canvas");
                c.width = v.videoWidth; c.height = v.videoHeight;
                const g = c.getContext("2d"); g.drawImage(v, 0, 0);
                return Array.from(g.getImageData(0, 0, c.width, c.height).data
                  .filter((_, i) => i % 4 === 0)).reduce((a, b) => a + b, 0); }"""
            )
        )
    assert pictures[0] != pictures[1]


def test_q_thresholds_and_the_blackboard_at_the_tick(tmp_path: Path, page: Page) -> None:
    (tmp_path / "q.yaml").write_text(Q_TREE)
    out = crux("run", str(tmp_path / "q.yaml"), "--runs", str(tmp_path / "runs"))
    trace = Path(re.search(r"^trace: (\S+)", out, re.M).group(1))  # type: ignore[union-attr]
    meta = {r["key"]: r["value"] for r in read_table(trace, "meta")}
    thresholds = json.loads(meta["q_thresholds"])["job/q_check"]
    writes = [b for b in read_table(trace, "blackboard") if b["key"] == "q_value"]
    assert [w["value"] for w in writes] == ["5.0", "9.5"]
    ticks = [t["tick"] for t in read_table(trace, "ticks")]
    server = ViewerServer(trace)
    server.start()
    try:
        page.goto(server.url)
        q = page.locator("#plot-q")
        expect(q.locator("polyline")).to_have_count(1)
        for name in ("success", "high", "low"):
            line = q.locator(f"line.limit.{name}")
            expect(line).to_have_count(1)
            assert float(line.get_attribute("data-value") or "") == thresholds[name]
            expect(q.locator(f"text.limit-label.{name}")).to_contain_text(
                f"{name} {thresholds[name]:.2f}"
            )
        row = page.locator('#board-table tr[data-key="q_value"]')
        first, second = writes[0]["tick"], writes[1]["tick"]
        scrub_to(page, ticks.index(first) - 1)
        expect(row).to_have_count(0)
        scrub_to(page, ticks.index(first))
        expect(row.locator("td")).to_have_text(["q_value", "5.0", "job/work/low_q", str(first)])
        expect(row).to_have_class("now")
        scrub_to(page, ticks.index(second) + 1)
        expect(row.locator("td")).to_have_text(["q_value", "9.5", "job/work/high_q", str(second)])
        expect(row).not_to_have_class("now")
        expect(page.locator("#board-title")).to_contain_text(f"after tick {second + 1}")
    finally:
        server.shutdown()
        server.server_close()
