"""crux eval on a small robot-free tree in the real simulated Lego cell: determinism across
runs and worker counts, the run folder, failure causes, exit codes, trace and video."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import imageio.v3 as iio
import pytest
from project import ROOT

from behaviours.context import RunContext
from crux.evaluation.campaign import (
    SETTINGS_FILE,
    TRIALS_FILE,
    Evaluation,
    ResumeError,
    evaluate,
)
from crux.evaluation.trial import TrialSpec, run_trial, trial_task
from crux.trace import read_table

TASK = str(ROOT / "tasks" / "lego_stack" / "task.yaml")
SETTLE_TICKS = 8  # wait 0.5 s at 15 Hz: ceil(0.5 * 15) = 8 ticks RUNNING
WORK_TICKS = 4

TREE = f"""
tree: tiny
root:
  sequence:
    name: main
    children:
      - wait: {{name: settle, seconds: 0.5}}
      - running: {{name: work, ticks: {WORK_TICKS}}}
      - fail: {{name: broken, reason: "the part is not there"}}
"""


@pytest.fixture
def tree(tmp_path: Path) -> str:
    path = tmp_path / "tiny.yaml"
    path.write_text(TREE)
    return str(path)


def _rows(doc_path: Path) -> list[dict]:
    return json.loads(doc_path.read_text())["rows"]


def test_same_seed_same_rows_whatever_the_workers(tree: str, tmp_path: Path) -> None:
    base = TrialSpec(tree=tree, task=TASK, seed=11)
    a = evaluate(Evaluation(base, trials=2), tmp_path / "a")
    b = evaluate(Evaluation(base, trials=2, workers=2), tmp_path / "b")
    c = evaluate(Evaluation(TrialSpec(tree=tree, task=TASK, seed=12), trials=2), tmp_path / "c")
    assert _rows(tmp_path / "a" / "results.json") == _rows(tmp_path / "b" / "results.json")
    assert a["rows"] == b["rows"]
    # trial i uses seed + i: seed 12's first trial is seed 11's second one
    assert c["rows"][0] | {"index": 1} == a["rows"][1]
    assert a["rows"][0]["pick_start"] != a["rows"][1]["pick_start"]


def test_report_names_the_failing_node_and_reason(tree: str, tmp_path: Path) -> None:
    doc = evaluate(Evaluation(TrialSpec(tree=tree, task=TASK, seed=0), trials=1), tmp_path)
    row = doc["rows"][0]
    assert row["outcome"] == "failure" and not row["success"] and not row["partial"]
    assert row["failed_node"] == "main/broken"
    assert row["failure_reason"] == "the part is not there"
    assert row["ticks"] == SETTLE_TICKS + WORK_TICKS + 1
    # the brick still lies where the scene put it: far from the goal on the base brick
    assert row["xy_error_mm"] > 50.0
    assert row["cycle_time_s"] == pytest.approx(row["ticks"] / 15.0, abs=1e-3)
    for key in ("success_rate", "success_ci95", "partial_rate", "max_force_n", "cycle_time_s"):
        assert key in doc["summary"]
    report = (tmp_path / "report.md").read_text()
    assert "main/broken: the part is not there" in report
    assert "success | 0/1" in report and "plots/summary.png" in report
    assert (tmp_path / "plots" / "summary.png").stat().st_size > 10_000


def test_each_trial_seeds_perception_from_its_own_seed(tree: str) -> None:
    seed_of = [trial_task(TrialSpec(tree=tree, task=TASK, seed=s))["perception"]["seed"]
               for s in (3, 3, 4)]  # fmt: skip
    assert seed_of[0] == seed_of[1] != seed_of[2]
    assert seed_of[0] != 3  # its own stream, not the scene generator's seed


def test_a_tree_success_that_ground_truth_denies_is_reported(tmp_path: Path) -> None:
    liar = tmp_path / "liar.yaml"
    liar.write_text("root:\n  succeed: {name: claims_done}\n")
    doc = evaluate(Evaluation(TrialSpec(tree=str(liar), task=TASK, seed=0), trials=1), tmp_path)
    row = doc["rows"][0]
    assert row["outcome"] == "success" and not row["success"] and row["failed_node"] is None
    cause = "tree SUCCESS but ground truth: not on the goal"
    assert doc["summary"]["failure_causes"] == {cause: 1}
    assert cause in (tmp_path / "report.md").read_text()


def test_run_resources_are_closed_once_each() -> None:
    """The oracle is both Segmenter and PoseEstimator: one object in a pair, closed once."""
    closed: list[str] = []

    class Closable:
        def __init__(self, name: str) -> None:
            self.name = name

        def close(self) -> None:
            closed.append(self.name)

    oracle, ik = Closable("oracle"), Closable("ik")
    RunContext(perception=(oracle, oracle), ik=ik).close()  # type: ignore[arg-type]
    assert sorted(closed) == ["ik", "oracle"]


def test_a_crashing_trial_is_an_error_row(tree: str) -> None:
    spec = TrialSpec(tree=tree, task=TASK, seed=0, overrides={"scene": {"name": "nowhere"}})
    row = run_trial(spec)
    assert row.outcome == "error" and "unknown scene 'nowhere'" in (row.failure_reason or "")


def test_trace_and_video_of_a_small_run(tree: str, tmp_path: Path) -> None:
    spec = TrialSpec(tree=tree, task=TASK, seed=3, video=True, trace=True)
    doc = evaluate(Evaluation(spec, trials=1), tmp_path)
    ticks = doc["rows"][0]["ticks"]
    trace = tmp_path / "trace.sqlite"
    rows = read_table(trace, "ticks")
    assert [r["tick"] for r in rows] == list(range(ticks))
    assert all(r["sim_time"] > r["tree_time"] for r in rows)  # the clock after the period
    assert rows[-1]["status"] == "FAILURE" and rows[0]["status"] == "RUNNING"
    assert rows[0]["gripper_width"] == pytest.approx(0.08, abs=1e-3)  # opened at reset
    assert 0.2 < rows[0]["ee_z"] < 0.8
    changes = read_table(trace, "status_changes")
    settle = [c for c in changes if c["path"] == "main/settle"]
    assert [(c["old"], c["new"]) for c in settle] == [
        ("INVALID", "RUNNING"),
        ("RUNNING", "SUCCESS"),
    ]
    assert settle[1]["duration"] == pytest.approx(
        SETTLE_TICKS / 15.0, abs=1e-3
    )  # 1 ms physics steps
    broken = [c for c in changes if c["path"] == "main/broken"]
    assert broken[0]["new"] == "FAILURE" and broken[0]["feedback"] == "the part is not there"
    assert read_table(trace, "trials") == [{"trial": 0, "seed": 3}]
    meta = {r["key"]: r["value"] for r in read_table(trace, "meta")}
    assert meta["schema_version"] == "2" and meta["tree"] == tree
    assert [n["path"] for n in read_table(trace, "nodes")] == [
        "main",
        "main/settle",
        "main/work",
        "main/broken",
    ]
    report = (tmp_path / "report.md").read_text()
    assert "[video-000.mp4](video-000.mp4)" in report and "[trace.sqlite](trace.sqlite)" in report
    frames = iio.imread(tmp_path / "video-000.mp4")
    # overview 320x240 beside the 224x224 wrist view scaled to 240x240
    assert frames.shape == (ticks, 240, 560, 3)
    assert frames[:, :, :320].mean() > 30  # a rendered cell, not a black frame


def test_a_resumed_evaluation_keeps_the_finished_trials_and_runs_the_rest(
    tree: str, tmp_path: Path
) -> None:
    base = TrialSpec(tree=tree, task=TASK, seed=5, trace=True)
    fresh = evaluate(Evaluation(base, trials=3), tmp_path / "fresh")
    run = tmp_path / "run"
    evaluate(Evaluation(base, trials=2), run)
    # a crash while trial 1's line was being written: trial 0 kept (its wall time marked, so a
    # rerun would show), trial 1 cut short; results.json never written
    first, second = (run / TRIALS_FILE).read_text().splitlines()
    entry = json.loads(first)
    (run / TRIALS_FILE).write_text(json.dumps(entry | {"wall_s": 123.0}) + "\n" + second[:40])
    (run / "results.json").unlink()
    seen: list[dict] = []
    doc = evaluate(Evaluation(base, trials=3), run, seen.append, resume=True)  # and extend to 3
    assert doc["rows"] == fresh["rows"]
    assert doc["timing"]["resumed"] == 1 and doc["timing"]["trial_wall_s"][0] == 123.0
    assert [r["index"] for r in seen][0] == 0 and sorted(r["index"] for r in seen) == [0, 1, 2]
    assert json.loads((run / "results.json").read_text())["rows"] == fresh["rows"]
    # trial 1 was recorded twice: its trace holds the second recording only
    ticks = [r for r in read_table(run / "trace.sqlite", "ticks") if r["trial"] == 1]
    assert [r["tick"] for r in ticks] == list(range(fresh["rows"][1]["ticks"]))
    # a folder of an earlier version, before TrialSpec had trace_frames and cell: it ran with
    # their defaults, so it resumes (nothing left to run)
    saved = json.loads((run / SETTINGS_FILE).read_text())
    for key in ("trace_frames", "cell"):
        del saved["base"][key]
    (run / SETTINGS_FILE).write_text(json.dumps(saved))
    assert evaluate(Evaluation(base, trials=3), run, resume=True)["rows"] == fresh["rows"]
    with pytest.raises(ResumeError, match="seed"):
        evaluate(Evaluation(replace(base, seed=6), trials=3), run, resume=True)
    assert json.loads((run / "results.json").read_text())["rows"] == fresh["rows"]  # untouched


def _crux(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": "egl"}
    cli = [sys.executable, "-c", "from crux.cli import app; app()"]
    return subprocess.run([*cli, *args], capture_output=True, text=True, cwd=cwd, env=env)


def test_crux_eval_exit_codes(tree: str, tmp_path: Path) -> None:
    ok = _crux("eval", tree, "--task", TASK, "--trials", "1", "--out", str(tmp_path / "ok"))
    assert ok.returncode == 0, ok.stderr
    assert "0/1 success" in ok.stdout and (tmp_path / "ok" / "report.md").is_file()
    below = _crux(
        "eval", tree, "--task", TASK, "--trials", "1", "--fail-under", "50",
        "--noise", "2,2", "--out", str(tmp_path / "below"),
    )  # fmt: skip
    assert below.returncode == 1
    doc = json.loads((tmp_path / "below" / "results.json").read_text())
    assert doc["perception"]["adapter"] == "oracle"
    assert doc["noise"] | {"bias_mm": 0.0, "bias_deg": 0.0} == {
        "distribution": "gaussian", "trans_mm": 2.0, "rot_deg": 2.0, "axes": "all",
        "bias_mm": 0.0, "bias_deg": 0.0,
    }  # fmt: skip
    report = (tmp_path / "below" / "report.md").read_text()
    assert "oracle adapter (ground truth + noise): gaussian 2.0 mm / 2.0 deg" in report
    bad_tree = tmp_path / "bad.yaml"
    bad_tree.write_text("root:\n  teleport: {}\n")
    invalid = _crux("eval", str(bad_tree), "--task", TASK, "--out", str(tmp_path / "x"))
    assert invalid.returncode == 2 and "bad.yaml:2:3" in invalid.stderr
    assert not (tmp_path / "x").exists()  # nothing ran
    headless = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    no_gl = subprocess.run(
        [sys.executable, "-c", "from crux.cli import app; app()", "eval", tree, "--task", TASK],
        capture_output=True, text=True, cwd=ROOT, env=headless,
    )  # fmt: skip
    assert no_gl.returncode == 2 and "MUJOCO_GL=egl" in no_gl.stderr
    bad_noise = _crux("eval", tree, "--task", TASK, "--noise", "2mm")
    assert bad_noise.returncode == 2 and "MM,DEG" in bad_noise.stderr
    no_out = _crux("eval", tree, "--task", TASK, "--resume")
    assert no_out.returncode == 2 and "--out" in no_out.stderr
