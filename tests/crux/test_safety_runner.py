"""A tree that asks for more than the envelope allows ends with outcome safety_stop: halted
through its halt path, the limit named in the result and the trace, the robot holding."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from skills_cell import ROOT, task

from behaviours.context import RunContext
from crux.compiler import compile_tree
from crux.runner import SAFETY_PATH, Runner, RunStatus
from crux.sim_cell import build_cell
from crux.trace import TraceWriter, read_table
from crux.yaml_source import deep_merge

TREE = """\
tree: press_too_hard
root:
  sequence:
    name: main
    children:
      - push_down: {name: press, force: 15.0, duration: 1.0}
"""


def test_a_press_over_the_force_limit_is_a_safety_stop(tmp_path: Path) -> None:
    tree = tmp_path / "press.yaml"
    tree.write_text(TREE)
    data, _ = task("lego_stack")
    data = deep_merge(data, {"safety": {"max_force": 10.0}})  # the press asks for 15 N
    cell = build_cell(data, seed=0)
    try:
        context = RunContext(robot=cell.robot, task=data)
        compiled = compile_tree(str(tree), task=data, task_file=str(ROOT / "tasks/lego_stack"),
                                context=context)  # fmt: skip
        runner = Runner(compiled, max_ticks=60)
        tracer = TraceWriter(tmp_path / "trace.sqlite", runner, frames_every=0)
        runner.on_tick = tracer.record
        try:
            result = runner.run()
        finally:
            tracer.close()
        assert result.outcome == RunStatus.SAFETY_STOP and result.exit_code == 1
        assert result.ticks == 1  # stopped on the tick that asked
        assert result.safety is not None and result.safety.limit == "command_force"
        assert (result.safety.value, result.safety.bound) == (15.0, 10.0)
        assert result.failure is not None and result.failure.path == SAFETY_PATH
        assert "command_force: commanded 15 N > 10 N" in result.failure.reason
        assert f"t={result.safety.time:.3f} s" in result.failure.reason
        assert result.halted == ["main/press"]  # its halt path ran
        rows = [r for r in read_table(tmp_path / "trace.sqlite", "blackboard")
                if r["writer"] == "safety"]  # fmt: skip
        assert [(r["tick"], r["key"]) for r in rows] == [(0, "safety/stop")]
        assert "command_force" in rows[0]["value"]
        start = cell.sim.state().ee_pose.p.copy()
        for _ in range(15):
            cell.robot.step()
        assert np.linalg.norm(cell.sim.state().ee_pose.p - start) < 1e-3
    finally:
        cell.sim.close()


def test_a_press_into_nothing_is_stopped_at_the_joint_margin(tmp_path: Path) -> None:
    tree = tmp_path / "press.yaml"
    tree.write_text(TREE)
    data, _ = task("lego_stack")  # 15 N is allowed, but from home nothing is underneath ...
    cell = build_cell(data, seed=0)
    try:
        context = RunContext(robot=cell.robot, task=data)
        compiled = compile_tree(str(tree), task=data, task_file=str(ROOT / "tasks/lego_stack"),
                                context=context)  # fmt: skip
        result = Runner(compiled, max_ticks=200).run()
        # ... and the press drives the elbow (joint 4) towards its limit until the envelope stops
        assert result.outcome == RunStatus.SAFETY_STOP
        assert result.safety is not None and result.safety.limit == "joint_margin"
        assert "joint 4" in result.safety.detail and result.safety.value < 0.05
        assert result.ticks > 10
    finally:
        cell.sim.close()
