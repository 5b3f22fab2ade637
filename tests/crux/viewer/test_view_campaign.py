"""The campaign page and the comparison of two evaluations: `/api/campaign`, `/api/compare`,
`crux trace diff` through the real CLI, and both pages in Debian's headless chromium.

The run folders are made by `crux eval` in the simulated cell with a scripted tree (a second
each): it fails at `job/stop` after a recovered failure at `job/seat/first`, and its variant
B succeeds at the tree level instead. Expected ticks and reasons are read from the traces.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Page, expect
from project import ROOT

from crux.trace import read_table
from crux.viewer.server import ViewerServer

CRUX = str(Path(sys.executable).with_name("crux"))
REASON = "gripper <b>empty</b>"  # markup in a reason: the page must show it as text
TREE_A = f"""\
tree: job_a
root:
  sequence:
    name: job
    children:
      - running: {{name: work, ticks: 5}}
      - fallback:
          name: seat
          children:
            - fail: {{name: first, reason: slipped}}
            - running: {{name: push, ticks: 2}}
      - fail: {{name: stop, reason: "{REASON}"}}
"""
TREE_B = TREE_A.replace(
    f'fail: {{name: stop, reason: "{REASON}"}}', "running: {name: stop, ticks: 2}"
)


def crux(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MUJOCO_GL": "egl", "COLUMNS": "160"}
    return subprocess.run(
        [CRUX, *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=180
    )


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """a: seeds 0-2 traced; b: seeds 1-3 traced (tree B); c: seed 50; d: a untraced."""
    root = tmp_path_factory.mktemp("campaigns")
    (root / "a.yaml").write_text(TREE_A)
    (root / "b.yaml").write_text(TREE_B)
    made = {}
    for name, tree, seed, trials, trace in [
        ("a", "a.yaml", 0, 3, True),
        ("b", "b.yaml", 1, 3, True),
        ("c", "a.yaml", 50, 1, True),
        ("d", "a.yaml", 0, 2, False),
    ]:
        out = root / name
        args = ["eval", str(root / tree), "--task", "lego_stack", "--trials", str(trials)]
        args += ["--seed", str(seed), "--out", str(out), "--trace" if trace else "--no-trace"]
        done = crux(*args)
        assert done.returncode == 0, done.stderr
        made[name] = out
    return made


@pytest.fixture()
def serve() -> Iterator:
    started: list[ViewerServer] = []

    def start(run: Path, other: Path | None = None) -> ViewerServer:
        s = ViewerServer(run, other=other)
        s.start()
        started.append(s)
        return s

    yield start
    for s in started:
        s.shutdown()
        s.server_close()


def get_json(url: str) -> tuple[int, dict]:
    try:
        with urllib.request.urlopen(url, timeout=10) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as err:
        return err.code, {}


def stop_failures(run: Path) -> dict[int, int]:
    """trial -> the tick at which the trace has job/stop change into FAILURE."""
    changes = read_table(run / "trace.sqlite", "status_changes")
    return {
        c["trial"]: c["tick"] for c in changes if c["path"] == "job/stop" and c["new"] == "FAILURE"
    }


def test_api_campaign_lists_every_trial_and_counts_failures_per_node(
    runs: dict[str, Path], serve
) -> None:
    status, data = get_json(serve(runs["a"]).url + "api/campaign")
    assert status == 200 and data["traced"] is True
    rows = json.loads((runs["a"] / "results.json").read_text())["rows"]
    assert [t["seed"] for t in data["trials"]] == [r["seed"] for r in rows] == [0, 1, 2]
    ticks = stop_failures(runs["a"])
    for t in data["trials"]:
        assert (t["outcome"], t["result"], t["failed_node"]) == ("failure", "fail", "job/stop")
        assert t["failure_reason"] == REASON
        assert t["replay_tick"] == ticks[t["index"]]  # the replay opens at the failure
    nodes = {n["path"]: n for n in data["nodes"]}
    assert list(nodes)[0] == "job" and len(nodes) == 6  # the whole tree, in reading order
    assert (nodes["job/stop"]["failures"], nodes["job/stop"]["failed_in"]) == (3, 3)
    # the fallback recovered from `first` in every trial: it failed in each, failing none
    assert (nodes["job/seat/first"]["failures"], nodes["job/seat/first"]["failed_in"]) == (0, 3)
    assert get_json(serve(runs["a"]).url + "api/campaign?run=1")[0] == 400


def test_untraced_campaign_names_the_failing_nodes_without_replays(
    runs: dict[str, Path], serve
) -> None:
    status, data = get_json(serve(runs["d"]).url + "api/campaign")
    assert status == 200 and data["traced"] is False
    assert [t["replay_tick"] for t in data["trials"]] == [None, None]
    assert [(n["path"], n["failures"]) for n in data["nodes"]] == [("job", 0), ("job/stop", 2)]


def test_compare_flips_only_common_seeds(runs: dict[str, Path], serve) -> None:
    status, data = get_json(serve(runs["a"], runs["b"]).url + "api/compare")
    assert status == 200 and data["common_seeds"] == 2
    assert data["trials"] == {"a": 3, "b": 3}  # the per-node counts are over all of them
    assert [f["seed"] for f in data["flipped"]] == [1, 2]  # seed 0 and 3 are in one run only
    assert [(f["a"]["outcome"], f["b"]["outcome"]) for f in data["flipped"]] == [
        ("failure", "success")
    ] * 2
    assert {n["path"]: (n["a"], n["b"]) for n in data["nodes"]} == {"job/stop": (3, 0)}


def test_crux_trace_diff_prints_the_comparison(runs: dict[str, Path]) -> None:
    done = crux("trace", "diff", str(runs["a"]), str(runs["b"]))
    assert done.returncode == 0, done.stderr
    assert "2 common seed(s)" in done.stdout
    a_line = done.stdout.splitlines()[0]  # how many trials the per-node counts are over
    assert a_line.startswith(f"A: {runs['a']} (") and a_line.endswith(", 3 trial(s))")
    assert any(
        line.split("│")[1:4] == [" job/stop ", " 3 ", " 0 "] for line in done.stdout.splitlines()
    )
    assert "2 trial(s) flipped" in done.stdout
    assert "seed 1: fail (failure at job/stop) -> fail (success)" in done.stdout
    assert "seed 0:" not in done.stdout


def test_crux_trace_diff_refuses_what_it_cannot_compare(
    runs: dict[str, Path], tmp_path: Path
) -> None:
    apart = crux("trace", "diff", str(runs["a"]), str(runs["c"]))
    assert apart.returncode == 2
    assert "no seed in common (seeds 0-2 against seeds 50-50)" in apart.stderr
    assert crux("view", str(runs["a"]), str(runs["c"])).returncode == 2
    empty = crux("trace", "diff", str(runs["a"]), str(tmp_path))
    assert empty.returncode == 2
    assert f"{tmp_path}: not an evaluation run folder" in empty.stderr


def test_campaign_page_filters_sorts_and_opens_the_replay_at_the_failure(
    runs: dict[str, Path], serve, page: Page
) -> None:
    server = serve(runs["a"])
    page.goto(server.url)
    rows = page.locator("#trials tbody tr")
    expect(rows).to_have_count(3)
    expect(rows.first.locator("td").nth(4)).to_have_text(REASON)  # as text, not markup
    expect(page.locator("#trials b")).to_have_count(0)
    page.locator("#filter").fill("2")
    expect(rows).to_have_count(1)
    expect(page.locator("#shown")).to_have_text("1 of 3 trials")
    page.locator("#filter").fill("")
    seed = page.locator('#trials th[data-key="seed"]')
    seed.click()  # already sorted by seed, ascending: now descending
    expect(rows.first.locator("td").first).to_have_text("2")
    page.locator("#result-filter").select_option("success")
    expect(rows).to_have_count(0)
    page.locator("#result-filter").select_option("")
    stop = page.locator('#tree .node[data-path="job/stop"]')
    expect(stop).to_have_attribute("data-failures", "3")
    expect(stop.locator("text.type")).to_contain_text("✗ 3")
    expect(page.locator('#tree .node[data-path="job/seat/first"] text.type')).to_contain_text(
        "failed in 3"
    )
    expect(page.locator("#hist-cycle .bar[data-count='3']")).to_have_count(1)
    page.locator('#trials tbody tr[data-index="1"]').click()
    tick = stop_failures(runs["a"])[1]
    expect(page.locator("#tick-label")).to_contain_text(f"tick {tick} /")
    expect(page.locator("#trial")).to_have_value("1")
    expect(page.locator("#detail-path")).to_have_text("job/stop")
    expect(page.locator("#detail-status")).to_have_text("FAILURE")
    expect(page.locator("#detail-reason")).to_have_text(REASON)
    # fit to view: the root is on screen and the whole tree as wide as its pane at most
    box = page.locator('#tree .node[data-path="job"]').bounding_box()
    assert box is not None and box["x"] >= 0 and box["y"] >= 0
    width = page.evaluate("document.getElementById('tree').getBoundingClientRect().width")
    assert width <= page.evaluate("document.getElementById('graph').clientWidth")
    # nothing touches in this tree: the F/T scale spans its 2 N floor and the task's contact
    # threshold lines (3 N for lego_stack), not +-1e-9 full height
    expect(page.locator("#plot-ft text").first).to_have_text("3.00")
    expect(page.locator("#plot-ft line.limit.contact")).to_have_count(2)
    page.go_back()
    page.locator('#tree .node[data-path="job/stop"]').click()  # a node: its first trial
    expect(page.locator("#trial")).to_have_value("0")
    expect(page.locator("#tick-label")).to_contain_text(f"tick {stop_failures(runs['a'])[0]} /")


def test_comparison_page_links_into_both_replays(runs: dict[str, Path], serve, page: Page) -> None:
    server = serve(runs["a"], runs["b"])
    page.goto(server.url)
    title = "trials failed at each node (all trials: A 3, B 3)"
    expect(page.locator("#nodes-title")).to_have_text(title)
    node = page.locator('#nodes tbody tr[data-path="job/stop"] td')
    expect(node).to_have_text(["job/stop", "3", "0", "-3"])
    flipped = page.locator("#flipped tbody tr")
    expect(flipped).to_have_count(2)
    expect(flipped.first.locator("td").first).to_have_text("1")
    expect(flipped.first.locator("a").first).to_have_text("fail (failure at job/stop)")
    flipped.first.locator("a").nth(1).click()  # B's replay of seed 1 (its trial 0)
    expect(page.locator("#trial")).to_have_value("0")
    b_ticks = read_table(runs["b"] / "trace.sqlite", "ticks")
    last = max(t["tick"] for t in b_ticks if t["trial"] == 0)
    expect(page.locator("#tick-label")).to_contain_text(f"tick {last} / {last}")
    expect(page.locator("#tick-label")).to_contain_text("root SUCCESS")
    page.go_back()
    page.locator("#flipped tbody tr").first.locator("a").first.click()  # A's, seed 1 = trial 1
    expect(page.locator("#trial")).to_have_value("1")
    expect(page.locator("#detail-path")).to_have_text("job/stop")


def test_campaign_page_counts_silent_failures(runs: dict[str, Path], serve, page: Page) -> None:
    """Tree B says SUCCESS where ground truth denies it (nothing was moved): all 3 silent."""
    page.goto(serve(runs["b"]).url)
    expect(page.locator("#summary")).to_have_text("3 trials · 0 success · 3 silent")
    page.goto(serve(runs["a"]).url)  # tree A fails: honest
    expect(page.locator("#summary")).to_have_text("3 trials · 0 success · 0 silent")


def test_campaign_page_pages_a_long_table(runs: dict[str, Path], serve, page: Page) -> None:
    """250 trials (run d's rows repeated): 100 rows at a time, a filter or sort back to the
    first page."""
    big = Path(str(runs["d"]) + "-250")
    doc = json.loads((runs["d"] / "results.json").read_text())
    rows = [dict(doc["rows"][i % 2], index=i, seed=i) for i in range(250)]
    big.mkdir()
    (big / "results.json").write_text(json.dumps({**doc, "trials": 250, "rows": rows}))
    page.goto(serve(big).url)
    body = page.locator("#trials tbody tr")
    expect(page.locator("#shown")).to_have_text("250 of 250 trials")
    expect(body).to_have_count(100)
    expect(page.locator("#rows")).to_have_text("rows 1–100")
    expect(page.locator("#prev")).to_be_disabled()
    page.locator("#next").click()
    page.locator("#next").click()
    expect(page.locator("#rows")).to_have_text("rows 201–250")
    expect(body).to_have_count(50)
    expect(body.first.locator("td").first).to_have_text("200")
    expect(page.locator("#next")).to_be_disabled()
    page.locator('#trials th[data-key="seed"]').click()  # descending, from the first page
    expect(body.first.locator("td").first).to_have_text("249")
    expect(page.locator("#rows")).to_have_text("rows 1–100")
    page.locator("#filter").fill("24")  # 24, 124, 224, 240-249
    expect(page.locator("#shown")).to_have_text("13 of 250 trials")
    expect(body).to_have_count(13)
    expect(page.locator("#next")).to_be_hidden()
