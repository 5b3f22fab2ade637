"""The trace as `crux eval --trace` pays for it: rows kept in memory and written in one
transaction per `COMMIT_EVERY_S`, the same tables as a commit after every tick; a killed run
keeps every tick it committed; `--trace-frames N|off` reaches the writer; tracing changes no
trial's row."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest
from project import ROOT
from typer.testing import CliRunner

from behaviours.context import RunContext
from crux.cli import app
from crux.compiler import compile_tree
from crux.evaluation.trial import TrialSpec, run_trial
from crux.problems import Problems
from crux.runner import Runner
from crux.sim_cell import make_sim_robot
from crux.task import load_task
from crux.trace import read_table

TABLES = ("meta", "trials", "nodes", "ticks", "status_changes", "blackboard", "frames")
TASK = str(ROOT / "tasks" / "lego_stack" / "task.yaml")
# status changes in several ticks, a blackboard write, a Q value, a retried failure
TREE = """\
tree: batched
root:
  sequence:
    name: job
    children:
      - running: {name: settle, ticks: 5}
      - set: {name: judge, key: q_value, value: 0.25}
      - fallback:
          name: recover
          children:
            - fail: {name: broken, reason: "not there"}
            - running: {name: hold, ticks: 7}
      - check: {name: confident, key: q_value, equals: 0.25}
"""


def _trace(folder: Path, commit_every_s: float, monkeypatch: pytest.MonkeyPatch) -> Path:
    """One run of TREE in the Lego cell (seed 0), wrist frames every 3 ticks."""
    import crux.trace

    monkeypatch.setattr(crux.trace, "COMMIT_EVERY_S", commit_every_s)
    folder.mkdir()
    (folder / "tree.yaml").write_text(TREE)
    spec, _ = load_task("lego_stack", Problems())
    assert spec is not None
    robot = make_sim_robot(dict(spec), 0)
    runner = Runner(compile_tree(folder / "tree.yaml", context=RunContext(robot=robot)))
    writer = crux.trace.TraceWriter(folder / "trace.sqlite", runner, seed=0, frames_every=3)
    runner.on_tick = writer.record
    assert runner.run().outcome == "success"
    writer.close()
    return writer.path


def test_a_batched_trace_equals_one_committed_every_tick(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    every_tick = _trace(tmp_path / "every_tick", 0.0, monkeypatch)
    batched = _trace(tmp_path / "batched", 3600.0, monkeypatch)  # one commit, at close
    for table in TABLES:
        assert read_table(batched, table) == read_table(every_tick, table), table
    ticks = read_table(batched, "ticks")
    assert [t["tick"] for t in ticks] == list(range(len(ticks))) and len(ticks) == 13
    assert {t["q"] for t in ticks[5:]} == {0.25}
    assert [f["tick"] for f in read_table(batched, "frames")] == [0, 3, 6, 9, 12]
    changes = {(c["path"], c["new"]) for c in read_table(batched, "status_changes")}
    assert ("job/recover/broken", "FAILURE") in changes


CHILD = """
import sys
from pathlib import Path
from behaviours.context import RunContext
from crux.cli import app
from crux.compiler import compile_tree
from crux.runner import Runner
from crux.trace import TraceWriter

runner = Runner(compile_tree(Path(sys.argv[1]), context=RunContext()), rate=200.0, realtime=True)
writer = TraceWriter(sys.argv[2], runner)
runner.on_tick = writer.record
runner.run()
"""


def _ticks(trace: Path) -> list[int]:
    db = sqlite3.connect(trace)
    try:
        return [r[0] for r in db.execute("SELECT tick FROM ticks ORDER BY tick")]
    except sqlite3.OperationalError:  # not created yet
        return []
    finally:
        db.close()


def test_a_killed_run_keeps_every_tick_it_committed(tmp_path: Path) -> None:
    (tmp_path / "tree.yaml").write_text("tree: long\nroot:\n  running: {ticks: 100000}\n")
    trace = tmp_path / "trace.sqlite"
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(tmp_path / "tree.yaml"), str(trace)], cwd=ROOT
    )
    try:
        deadline = time.monotonic() + 60
        while len(_ticks(trace)) < 60:  # two commits at 200 Hz, 0.25 s apart
            assert child.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        seen = len(_ticks(trace))
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
    ticks = _ticks(trace)
    assert len(ticks) >= seen and ticks == list(range(len(ticks)))
    db = sqlite3.connect(trace)
    assert db.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    db.close()


SMALL = """
tree: small
root:
  sequence:
    children:
      - wait: {name: settle, seconds: 0.5}
      - fail: {name: broken, reason: "the part is not there"}
"""


def test_trace_frames_and_tracing_change_no_row(tmp_path: Path) -> None:
    (tmp_path / "small.yaml").write_text(SMALL)
    base = TrialSpec(tree=str(tmp_path / "small.yaml"), task=TASK, seed=4)
    rows = {}
    for name, spec in {
        "untraced": base,
        "frames off": replace(base, trace=True, trace_frames=0),
        "frames every 4": replace(base, trace=True, trace_frames=4),
    }.items():
        (tmp_path / name).mkdir()
        rows[name] = run_trial(replace(spec, run_dir=str(tmp_path / name))).row()
    assert rows["frames off"] == rows["untraced"] == rows["frames every 4"]
    assert rows["untraced"]["ticks"] == 9  # 8 waiting at 15 Hz, then the failure
    assert not (tmp_path / "untraced" / "trace.sqlite").exists()
    assert read_table(tmp_path / "frames off" / "trace.sqlite", "frames") == []
    assert not (tmp_path / "frames off" / "frames").exists()
    frames = read_table(tmp_path / "frames every 4" / "trace.sqlite", "frames")
    assert [f["tick"] for f in frames] == [0, 4, 8]


def test_crux_eval_trace_frames_option(tmp_path: Path) -> None:
    (tmp_path / "small.yaml").write_text(SMALL)
    tree = str(tmp_path / "small.yaml")
    out = tmp_path / "run"
    cli = CliRunner()
    args = ["eval", tree, "--task", TASK, "--trials", "1"]
    off = cli.invoke(app, [*args, "--trace", "--trace-frames", "off", "--out", str(out)])
    assert off.exit_code == 0, off.output
    assert len(read_table(out / "trace.sqlite", "ticks")) == 9
    assert read_table(out / "trace.sqlite", "frames") == []
    untraced = cli.invoke(app, [*args, "--trace-frames", "5"])
    assert untraced.exit_code == 2 and "add --trace" in untraced.output
    zero = cli.invoke(app, [*args, "--trace", "--trace-frames", "0"], env={"COLUMNS": "400"})
    assert zero.exit_code == 2 and "'0' is not a tick count >= 1 or 'off'" in zero.output
