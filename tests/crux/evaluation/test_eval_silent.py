"""Silent failures (tree SUCCESS that ground truth denies) in every eval report, and the
`crux eval --max-silent RATE` gate, on real one-tick evaluations in the simulated Lego cell."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

from project import ROOT

TASK = str(ROOT / "tasks" / "lego_stack" / "task.yaml")
LIAR = "root:\n  succeed: {name: claims_done}\n"  # SUCCESS at once, the brick never moved
HONEST = 'root:\n  fail: {name: gives_up, reason: "not there"}\n'


def _crux(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": "egl"}
    cli = [sys.executable, "-c", "from crux.cli import app; app()"]
    return subprocess.run([*cli, *args], capture_output=True, text=True, cwd=ROOT, env=env)


def _eval(tree: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    return _crux("eval", str(tree), "--task", TASK, "--trials", "2", "--out", str(out), *extra)


def test_silent_failures_are_counted_and_gate_the_exit_code(tmp_path: Path) -> None:
    liar, honest = tmp_path / "liar.yaml", tmp_path / "honest.yaml"
    liar.write_text(LIAR)
    honest.write_text(HONEST)

    gated = _eval(liar, tmp_path / "gated", "--max-silent", "0.5")
    assert gated.returncode == 1, gated.stderr
    assert "silent failures: 2/2 = 1 exceeds --max-silent 0.5" in gated.stderr
    assert "0/2 success, 0 partial, 2 silent, 0 error(s)" in gated.stdout  # the console line
    run = tmp_path / "gated"  # the whole report is written before the exit
    summary = json.loads((run / "results.json").read_text())["summary"]
    assert (summary["silent_failure"], summary["silent_failure_rate"]) == (2, 1.0)
    assert summary["silent_failure_ci95"][0] > 0.3
    report = (run / "report.md").read_text()
    assert "| silent failure (tree SUCCESS, ground truth denies) | 2/2 = 100.0 % " in report
    with (run / "trials.csv").open() as f:
        assert [r["silent_failure"] for r in csv.DictReader(f)] == ["True", "True"]

    allowed = _eval(liar, tmp_path / "allowed", "--max-silent", "1")
    assert allowed.returncode == 0, allowed.stderr
    assert "silent failures" not in allowed.stderr

    # a tree that fails is honest: nothing silent, the gate at 0 passes
    failing = _eval(honest, tmp_path / "failing", "--max-silent", "0")
    assert failing.returncode == 0, failing.stderr
    summary = json.loads((tmp_path / "failing" / "results.json").read_text())["summary"]
    assert (summary["silent_failure"], summary["silent_failure_rate"]) == (0, 0.0)
    assert (
        "| silent failure (tree SUCCESS, ground truth denies) | 0/2 = 0.0 % "
        in (tmp_path / "failing" / "report.md").read_text()
    )


def test_max_silent_must_be_a_fraction(tmp_path: Path) -> None:
    liar = tmp_path / "liar.yaml"
    liar.write_text(LIAR)
    for value in ("5", "-0.1", "nan"):
        bad = _eval(liar, tmp_path / value, "--max-silent", value)
        assert bad.returncode == 2
        assert "is not a fraction 0..1" in bad.stderr
        assert not (tmp_path / value).exists()  # refused before anything ran
