"""The seat checks a fault cannot fake: the F/T tare that catches a drifting bias in free space,
and the seat height touched on the released part (issue 28, item 3)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import py_trees
from skills_cell import robot, task

from behaviours.context import RunContext
from behaviours.manipulation import CONTACT_KEY
from behaviours.skill_leaf import pose_key
from crux.compiler import compile_tree
from crux.evaluation.fault_injection import FaultInjector
from crux.evaluation.fault_models import FTBiasDrift, FTSpike
from crux.runner import Runner, RunResult, RunStatus
from skills.robot import Pose, Robot


def _run(
    tmp_path: Path, text: str, cell: Robot, blackboard: dict[str, Pose] | None = None
) -> RunResult:
    tree = tmp_path / "t.yaml"
    tree.write_text(text)
    data, _ = task("lego_stack")
    compiled = compile_tree(tree, task=data, task_file="task.yaml", context=RunContext(robot=cell))
    runner = Runner(compiled, max_ticks=200)  # a new run starts from an empty blackboard
    for key, value in (blackboard or {}).items():
        py_trees.blackboard.Blackboard.set(key, value)
    return runner.run()


TARE = "root:\n  tare: {name: tare_free}\n"


def _drifting(rate: float, seconds: float) -> Robot:
    """The Lego cell with its F/T bias drifting `rate` N/s from the start, run `seconds` s."""
    drift = FTBiasDrift(type="ft_bias_drift", phase="start", delay=(0.0, 0.0), rate=rate)
    faulty = FaultInjector(robot("lego_stack"), [drift], seed=0).below
    for _ in range(round(seconds / faulty.period)):
        faulty.step()
    return faulty


def test_tare_passes_a_still_sensor_and_fails_a_drifting_one(tmp_path: Path) -> None:
    assert _run(tmp_path, TARE, robot("lego_stack")).outcome == RunStatus.SUCCESS
    faulty = _drifting(5.0, 2.0)  # 2 s of drift (10 N) before the tare: the tare takes it off ...
    result = _run(tmp_path, TARE, faulty)
    # ... and the reading keeps moving while the tool is held still
    assert result.outcome == RunStatus.FAILURE and result.failure is not None
    assert result.failure.path == "tare_free"
    rate = float(result.failure.reason.split("drifting ")[1].split(" N/s")[0])
    assert 4.0 < rate < 6.0, result.failure.reason
    taken = float(result.failure.reason.split("took ")[1].split(" N")[0])
    assert 9.0 < taken <= 10.0, result.failure.reason


def test_tare_lets_a_short_spike_in_the_hold_pass(tmp_path: Path) -> None:
    # a knock (100 N for 0.1 s) while the tool is held still is no drift: the check takes the
    # median rate over the hold's ticks (the last reading alone failed 11 of 100 spike trials)
    sim = robot("lego_stack")
    spike = FTSpike(type="ft_spike", phase="start", delay=(2.22, 2.22), force=100.0)
    injector = FaultInjector(sim, [spike], seed=0)
    for _ in range(30):
        injector.below.step()
    assert not injector.events  # not yet: it fires at the hold's last reading
    assert _run(tmp_path, TARE, injector.below).outcome == RunStatus.SUCCESS
    assert [e.kind for e in injector.events] == ["ft_spike"]


UNLOADED = "root:\n  unloaded: {name: no_load}\n"


def test_unloaded_passes_a_tared_sensor_and_fails_a_bias_that_moved_since(tmp_path: Path) -> None:
    assert _run(tmp_path, UNLOADED, robot("lego_stack")).outcome == RunStatus.SUCCESS
    # 1 N/s, under the tare's 1.5 N/s: it passes the tare, and 2 s later adds 2 N, which a
    # 3 N touch then stops at after only 1 N of real contact
    faulty = _drifting(1.0, 0.0)
    assert _run(tmp_path, TARE, faulty).outcome == RunStatus.SUCCESS
    for _ in range(round(2.0 / faulty.period)):
        faulty.step()
    result = _run(tmp_path, UNLOADED, faulty)
    assert result.outcome == RunStatus.FAILURE and result.failure is not None
    assert result.failure.path == "no_load"
    force = float(result.failure.reason.split("reads ")[1].split(" N")[0])
    assert 1.8 < force < 3.0, result.failure.reason


CHECK = "root:\n  seat_height: {name: check, target: base_brick, height: 0.0284, tolerance: 0.0003}"


def test_seat_height_reads_the_touch_in_the_targets_frame(tmp_path: Path) -> None:
    cell = robot("lego_stack")
    turned = Pose.from_xyz_rpy([0.5, 0.08, 0.0032], [0.0, 0.0, 0.7])
    touch = {pose_key("base_brick"): turned}

    def at(z: float) -> dict[str, Pose]:
        return {**touch, CONTACT_KEY: Pose(turned.apply(np.array([0.004, -0.002, z])), turned.q)}

    assert _run(tmp_path, CHECK, cell, at(0.0286)).outcome == RunStatus.SUCCESS
    proud = _run(tmp_path, CHECK, cell, at(0.0284 + 0.0017))  # on the stud tops
    assert proud.outcome == RunStatus.FAILURE and proud.failure is not None
    assert "+1.70 mm from seated (proud" in proud.failure.reason
    low = _run(tmp_path, CHECK, cell, at(0.0184))  # nothing where the part should be
    assert low.failure is not None and "-10.00 mm from seated (too low)" in low.failure.reason
    none = _run(tmp_path, CHECK, cell, touch)
    assert none.failure is not None and "no contact recorded" in none.failure.reason
