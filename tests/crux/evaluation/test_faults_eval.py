"""`crux eval --faults`: the docs example runs, every injection is logged and counted per
fault type in results.json and report.md; a broken fault file is a located error, exit 2."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

from project import ROOT

from crux.evaluation.audit import fault_class, fault_counts
from crux.trace import read_table


def _crux(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": "egl"}
    cli = [sys.executable, "-c", "from crux.cli import app; app()"]
    return subprocess.run([*cli, *args], capture_output=True, text=True, cwd=ROOT, env=env)


def _docs_example() -> str:
    text = (ROOT / "docs" / "safety.md").read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", text, re.S)
    assert len(blocks) == 1, "docs/safety.md should have one yaml example"
    return blocks[0]


def test_the_docs_example_injects_both_faults_and_the_report_counts_them(tmp_path: Path) -> None:
    spec = tmp_path / "faults.yaml"
    spec.write_text(_docs_example())
    out = tmp_path / "run"
    done = _crux("eval", "trees/lego_stack_mppe.yaml", "--task", "lego_stack", "--noise", "0,0",
                 "--trials", "2", "--faults", str(spec), "--trace", "--out", str(out))  # fmt: skip
    assert done.returncode == 0, done.stderr
    doc = json.loads((out / "results.json").read_text())
    assert [f["type"] for f in doc["faults"]] == ["slip", "bad_action"]
    for row in doc["rows"]:
        kinds = [f["kind"] for f in row["faults"]]
        assert kinds == ["slip", "bad_action"], row  # in that order: transport, then insertion
        # the NaN command is refused: a safety stop, an abort with every limit kept
        assert (
            row["outcome"] == "safety_stop" and row["safety_stop"]["limit"] == "command_not_finite"
        )
        assert row["unsafe"] is None and fault_class(row) == "aborted_safely"
    counts = doc["summary"]["faults"]
    expected = {"trials": 2, "injected": 2, "recovered": 0, "aborted_safely": 2,
                "silent_failure": 0, "unsafe": 0}  # fmt: skip
    assert counts == {"slip": expected, "bad_action": expected}
    assert doc["summary"]["unsafe"] == 0
    assert doc["summary"]["safety_stops"] == {"command_not_finite": 2}
    report = (out / "report.md").read_text()
    assert "| slip | 2 | 2 | 0 | 2 | 0 | 0 |" in report
    assert "| bad_action | 2 | 2 | 0 | 2 | 0 | 0 |" in report
    assert "trial 1 (seed 1): command_not_finite at t=" in report
    rows = read_table(out / "trace.sqlite", "blackboard")
    logged = sorted((r["trial"], r["key"]) for r in rows if r["writer"] in ("faults", "safety"))
    assert logged == sorted(
        (t, k) for t in (0, 1) for k in ("faults/slip", "faults/bad_action", "safety/stop")
    )


def test_a_fault_file_with_an_unknown_type_or_key_is_a_located_error(tmp_path: Path) -> None:
    spec = tmp_path / "bad.yaml"
    spec.write_text("faults:\n  - type: slip\n    offset_mm: [2, 3]\n    wobble: 1\n")
    done = _crux("eval", "trees/lego_stack_mppe.yaml", "--task", "lego_stack", "--trials", "1",
                 "--faults", str(spec), "--out", str(tmp_path / "run"))  # fmt: skip
    assert done.returncode == 2
    assert f"{spec}:4:5: unknown key 'faults.0.wobble'" in done.stderr
    assert not (tmp_path / "run").exists()  # nothing ran
    spec.write_text("faults:\n  - type: meteor\n")
    done = _crux("eval", "trees/lego_stack_mppe.yaml", "--task", "lego_stack", "--trials", "1",
                 "--faults", str(spec), "--out", str(tmp_path / "run"))  # fmt: skip
    assert done.returncode == 2 and f"{spec}:2:5:" in done.stderr and "meteor" in done.stderr


def test_counts_put_each_injected_trial_in_one_class() -> None:
    def row(success: bool, outcome: str, unsafe: str | None, kinds: list[str]) -> dict:
        faults = [{"kind": k, "time": 1.0, "detail": ""} for k in kinds]
        return {"success": success, "outcome": outcome, "unsafe": unsafe, "faults": faults}

    rows = [
        row(True, "success", None, ["slip"]),
        row(False, "failure", None, ["slip", "ft_spike"]),
        row(False, "success", None, ["slip"]),
        row(False, "safety_stop", "not stopped: force", ["ft_spike"]),
        row(True, "success", None, []),  # configured but never injected
    ]
    counts = fault_counts(rows, ["ft_spike", "slip", "target_push"])
    keys = ("trials", "injected", "recovered", "aborted_safely", "silent_failure", "unsafe")
    assert counts["slip"] == dict(zip(keys, (5, 3, 1, 1, 1, 0), strict=True))
    assert counts["ft_spike"] == dict(zip(keys, (5, 2, 0, 1, 0, 1), strict=True))
    assert counts["target_push"]["injected"] == 0
    assert list(counts) == ["ft_spike", "slip", "target_push"]  # FAULT_TYPES order


def test_a_task_specs_faults_and_safety_sections_are_validated_with_locations(
    tmp_path: Path,
) -> None:
    from crux.problems import Problems
    from crux.task import load_task

    text = (ROOT / "tasks" / "lego_stack" / "task.yaml").read_text()
    lines = text.count("\n")
    path = tmp_path / "task.yaml"
    path.write_text(text + "faults:\n  - type: ft_spike\n    force: -3.0\n")
    problems = Problems()
    assert load_task(str(path), problems, check_files=False)[0] is None
    assert [str(p) for p in problems] == [
        f"{path}:{lines + 3}:12: 'faults.0.force': Input should be greater than 0, got -3.0"
    ]
    path.write_text(text.replace("  max_speed: 0.5", "  max_sped: 0.5"))
    problems = Problems()
    assert load_task(str(path), problems, check_files=False)[0] is None
    (problem,) = problems
    line = text[: text.index("  max_speed: 0.5")].count("\n") + 1
    assert str(problem).startswith(f"{path}:{line}:3: unknown key 'safety.max_sped'")
