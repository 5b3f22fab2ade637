"""Gripper and guarded-approach skills against the real SimRobot."""

from __future__ import annotations

import numpy as np
from skills_cell import robot, run

from sim.scripted import ScriptedInsertion
from skills.contact import GuardedApproach
from skills.detect import DOWN
from skills.grasp import Grasp, Release
from skills.motion import CartesianMove
from skills.robot import Pose


def test_grasp_fails_when_the_fingers_close_on_nothing() -> None:
    cell = robot("lego_stack")
    grasp = Grasp(cell)
    grasp.start(force=40.0)
    result, _ = run(grasp, cell, 40)
    assert result.status == "failure"
    assert "closed on nothing" in result.reason
    assert cell.state().gripper_width < 0.003


def test_grasp_holds_the_brick_and_release_opens() -> None:
    cell = robot("lego_stack", seed=2)
    # Set-up with ground truth (the test is the evaluator): the TCP at the brick's grasp pose.
    script = ScriptedInsertion(cell, cell.ground_truth)
    for _ in script.move_to(script.grasp_tcp()):
        pass
    grasp = Grasp(cell)
    grasp.start(force=70.0)
    result, _ = run(grasp, cell, 40)
    assert result.status == "success", result.reason
    width = cell.state().gripper_width
    assert abs(width - 0.0158) < 0.003  # the brick is 15.8 mm wide
    release = Release(cell)
    release.start(width=0.07)
    result, _ = run(release, cell, 40)
    assert result.status == "success", result.reason
    assert cell.state().gripper_width > 0.068


def _above_table(cell, height: float) -> None:
    move = CartesianMove(cell, None)
    move.start(Pose(np.array([0.38, 0.2, height]), DOWN))
    result, _ = run(move, cell, 100)
    assert result.status == "success"


def test_guarded_approach_stops_at_the_force_threshold() -> None:
    cell = robot("lego_stack")
    _above_table(cell, 0.03)
    guarded = GuardedApproach(cell)
    guarded.start(np.array([0.0, 0.0, -1.0]), speed=0.02, threshold=5.0, max_travel=0.1)
    result, _ = run(guarded, cell, 200)
    assert result.status == "success", result.reason
    assert 5.0 <= guarded.force < 12.0  # 2 cm/s: at most one period of overshoot
    # Once stopped it holds: the contact force does not build up.
    for _ in range(15):
        cell.step()
    assert np.linalg.norm(cell.state().wrench[:3]) < 12.0


def test_guarded_approach_fails_when_the_travel_is_used_up() -> None:
    cell = robot("lego_stack")
    _above_table(cell, 0.2)
    z0 = cell.state().ee_pose.p[2]
    guarded = GuardedApproach(cell)
    guarded.start(np.array([0.0, 0.0, -1.0]), speed=0.02, threshold=5.0, max_travel=0.03)
    result, _ = run(guarded, cell, 200)
    assert result.status == "failure"
    assert "no contact within 30 mm" in result.reason
    # The target went 30 mm down; the TCP trails it by the impedance lag (~4 mm at 2 cm/s).
    assert 0.024 < z0 - cell.state().ee_pose.p[2] <= 0.031
