"""`crux trace summary`: RUNNING time, outcome counts and every originating failure.

Expected values come from the trees' definitions (the `running` leaf's tick counts at the
runner's 15 Hz), not from the summary code.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from behaviours.context import RunContext
from crux.compiler import compile_tree
from crux.runner import Runner
from crux.trace import TraceWriter
from crux.viewer.summary import connect, summarise

CRUX = str(Path(sys.executable).with_name("crux"))
RATE = 15.0
RETRY_TREE = """\
tree: retrying
root:
  sequence:
    name: job
    children:
      - running: {name: approach, ticks: 9}
      - retry:
          name: seat
          attempts: 3
          child:
            running: {name: insert_policy, ticks: 4, then: failure}
"""


def record(tree_text: str, folder: Path) -> Path:
    """Run a robot-free tree to its end, writing the trace as `crux run` does."""
    tree = folder / "tree.yaml"
    tree.write_text(tree_text)
    runner = Runner(compile_tree(tree, context=RunContext()), rate=RATE)
    writer = TraceWriter(folder / "trace.sqlite", runner)
    runner.on_tick = writer.record
    runner.run()
    writer.close()
    return writer.path


@pytest.fixture(scope="module")
def retried(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return record(RETRY_TREE, tmp_path_factory.mktemp("retry"))


def test_every_attempt_is_a_failure_at_the_leaf(retried: Path) -> None:
    db = connect(retried)
    s = summarise(db, 0)
    db.close()
    assert s.outcome == "FAILURE"
    # the retry's own final FAILURE has a failing child in that tick: not an origin
    assert [f.path for f in s.failures] == ["job/seat/insert_policy"] * 3
    assert {f.reason for f in s.failures} == {"failed after 4 ticks, as configured"}
    ticks = [f.tick for f in s.failures]
    # approach ends at tick 9; each attempt is RUNNING for 4 ticks, fails in the 5th
    assert ticks == [9 + 4, 9 + 4 + 5, 9 + 4 + 5 + 5]
    assert s.ticks == ticks[-1] + 1
    nodes = {n.path: n for n in s.nodes}
    assert nodes["job/approach"].running_time == pytest.approx(9 / RATE)
    assert nodes["job/approach"].successes == 1
    assert nodes["job/seat/insert_policy"].failures == 3
    assert nodes["job/seat/insert_policy"].running_time == pytest.approx(3 * 4 / RATE)
    assert nodes["job/seat"].failures == 1
    assert nodes["job"].running_time == pytest.approx(ticks[-1] / RATE)


def test_cli_prints_each_failure_with_path_reason_and_tick(retried: Path) -> None:
    env = {**os.environ, "COLUMNS": "160"}
    done = subprocess.run(
        [CRUX, "trace", "summary", str(retried.parent)],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    assert "trial 0: FAILURE after 24 ticks" in done.stdout
    assert "3 failure(s)" in done.stdout
    for tick in (13, 18, 23):
        line = f"tick {tick} (t={tick / RATE:.2f} s): job/seat/insert_policy: failed after 4 ticks"
        assert line in done.stdout
    row = next(ln for ln in done.stdout.splitlines() if "job/seat/insert_policy " in ln)
    assert f"{12 / RATE:.3f}" in row  # 3 attempts x 4 RUNNING ticks


def test_cli_refuses_a_folder_without_trace_and_an_unknown_trial(
    retried: Path, tmp_path: Path
) -> None:
    missing = subprocess.run(
        [CRUX, "trace", "summary", str(tmp_path)], capture_output=True, text=True, timeout=60
    )
    assert missing.returncode == 2 and "no trace.sqlite" in missing.stderr
    unknown = subprocess.run(
        [CRUX, "trace", "summary", str(retried), "--trial", "7"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert unknown.returncode == 2 and "no trial 7" in unknown.stderr
