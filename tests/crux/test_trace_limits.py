"""The thresholds a trace records for the replay's plots: the task's contact threshold, the
envelope's force limit, and each q_success node's three Q thresholds as its policy resolves
them (the sidecar's calibrated lambdas times R), read back from the trace file."""

from __future__ import annotations

import json
from pathlib import Path

from project import ROOT

from behaviours.context import RunContext
from crux.compiler import compile_tree
from crux.problems import Problems
from crux.runner import Runner
from crux.sim_cell import make_sim_robot
from crux.task import load_task
from crux.trace import TraceWriter, read_table
from skills.learning.policy_files import read_sidecar

TREE = """\
tree: q_limits
root:
  fallback:
    name: job
    children:
      - running: {name: wait, ticks: 2}
      - q_success: {name: q_check, held: brick, policy: policies/lego_stack}
"""


def traced_meta(folder: Path, context: RunContext) -> dict[str, str]:
    (folder / "tree.yaml").write_text(TREE)
    runner = Runner(compile_tree(folder / "tree.yaml", context=context))
    writer = TraceWriter(folder / "trace.sqlite", runner, frames_every=0)
    runner.on_tick = writer.record
    runner.run()
    writer.close()
    return {r["key"]: r["value"] for r in read_table(writer.path, "meta")}


def test_the_trace_records_the_force_and_q_thresholds(tmp_path: Path) -> None:
    spec, _ = load_task("lego_stack", Problems())
    assert spec is not None
    task = dict(spec)
    meta = traced_meta(tmp_path, RunContext(robot=make_sim_robot(task, 0), task=task))
    assert float(meta["contact_force_n"]) == task["critical_segment"]["force_threshold"] == 3.0
    assert float(meta["max_force_n"]) == task["safety"]["max_force"] == 200.0
    calibrated = read_sidecar(str(ROOT / "policies/lego_stack"))["q_success_calibrated"]
    q = json.loads(meta["q_thresholds"])["job/q_check"]
    assert q["reward"] == 10.0
    for line in ("success", "high", "low"):
        assert q[line] == calibrated[f"lambda_{line}"] * 10.0


def test_a_robot_free_run_without_a_task_records_only_the_q_thresholds(tmp_path: Path) -> None:
    meta = traced_meta(tmp_path, RunContext())
    assert "contact_force_n" not in meta and "max_force_n" not in meta
    assert set(json.loads(meta["q_thresholds"])) == {"job/q_check"}
