"""Cartesian motion against the real SimRobot: reach, IK rejection before moving, halt."""

from __future__ import annotations

import numpy as np
from skills_cell import checker, robot, run, task

from skills.detect import DOWN
from skills.motion import CartesianMove
from skills.robot import Pose


def test_move_reaches_the_goal_within_a_millimetre_and_stays_below_the_speed() -> None:
    cell = robot("lego_stack")
    _, spec = task("lego_stack")
    goal = Pose(np.array([0.45, -0.1, 0.12]), DOWN)
    move = CartesianMove(cell, checker(spec))
    start = cell.state().ee_pose
    move.start(goal, speed=0.1)
    speeds: list[float] = []
    result, ticks = run(
        move, cell, 200, lambda: speeds.append(np.linalg.norm(cell.state().ee_twist[:3]))
    )
    assert result.status == "success", result.reason
    dp, dr = cell.state().ee_pose.distance(goal)
    assert dp < 1e-3 and dr < 0.02
    # Smoothstep at 0.1 m/s average peaks at 1.5x; the controller may overshoot a little.
    assert max(speeds) < 0.2
    assert ticks * cell.period >= start.distance(goal)[0] / 0.1


def test_ik_rejects_an_unreachable_target_before_moving() -> None:
    cell = robot("lego_stack")
    _, spec = task("lego_stack")
    before = cell.state().ee_pose
    move = CartesianMove(cell, checker(spec))
    move.start(Pose(np.array([1.3, 0.0, 0.2]), DOWN))
    result = move.tick()
    assert result.status == "failure"
    assert "rejected" in result.reason and "IK" in result.reason
    for _ in range(10):
        cell.step()
    assert cell.state().ee_pose.distance(before)[0] < 1e-3


def test_ik_rejects_a_pose_beyond_the_joint_limits() -> None:
    _, spec = task("lego_stack")
    cell = robot("lego_stack")
    # Straight up above the base: the elbow would have to stretch past its limit.
    reach = checker(spec).check(cell.state().q, Pose(np.array([0.0, 0.0, 1.3]), DOWN))
    assert not reach.ok and ("limit" in reach.reason or "short" in reach.reason)


def test_halt_holds_the_pose_where_it_was_halted() -> None:
    cell = robot("lego_stack")
    move = CartesianMove(cell, None)
    move.start(Pose(np.array([0.45, 0.1, 0.15]), DOWN), speed=0.1)
    for _ in range(8):
        move.tick()
        cell.step()
    move.halt()
    halted = cell.state().ee_pose
    for _ in range(30):
        cell.step()
    # Stops within the braking distance of a 0.1 m/s move under 600 N/m impedance.
    assert cell.state().ee_pose.distance(halted)[0] < 0.01
    later = cell.state().ee_pose
    for _ in range(15):
        cell.step()
    assert cell.state().ee_pose.distance(later)[0] < 2e-4
