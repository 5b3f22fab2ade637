"""The FR3 backend over pylibfranka against franka-sim, the Franka network protocol server
(tests/support/franka_sim.py starts it on loopback, with motion limits enforced so that the
server checks the torque rate as a robot does)."""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from franka_sim import FRANKA_SIM_GROUP, LIVE_LOOP, FrankaSim, franka_sim  # noqa: F401 (the fixture)

from control.impedance import Q_HOME
from fr3.robot import FR3Robot, LoopConfig

franka = pytest.importorskip("pylibfranka", reason="the fr3 extra: pip install 'crux[fr3]'")

pytestmark = [FRANKA_SIM_GROUP, LIVE_LOOP]
# The server steps MuJoCo in Python on the same 2 shared cores: it runs below real time and its
# packets come late, which a robot's do not (10-20 ms apart is common here, and a stall of
# 94-112 ms was measured with nothing else of the suite running). The loop's own limits are
# tested against the stand-in (test_standin.py); here they are loose enough not to trip on the
# server's pace.
SLOW_SERVER = LoopConfig(handle_signals=False, max_cycle_s=0.25, stale_after_s=1.0)


@pytest.fixture(scope="module", autouse=True)
def _enforce_motion_limits() -> Iterator[None]:
    """Before the server starts (module fixtures start in order of request: this one first)."""
    old = os.environ.get("FRANKA_SIM_ENFORCE_MOTION_LIMITS")
    os.environ["FRANKA_SIM_ENFORCE_MOTION_LIMITS"] = "1"
    yield
    if old is None:
        del os.environ["FRANKA_SIM_ENFORCE_MOTION_LIMITS"]
    else:
        os.environ["FRANKA_SIM_ENFORCE_MOTION_LIMITS"] = old


@pytest.fixture(scope="module")
def arm(franka_sim: FrankaSim) -> Any:  # noqa: F811 (the fixture)
    return franka.Robot(franka_sim.host, franka.RealtimeConfig.kIgnore)


@pytest.fixture(scope="module")
def hand(franka_sim: FrankaSim) -> Any:  # noqa: F811
    return franka.Gripper(franka_sim.host)


def test_connects_and_reads_the_state(arm: Any, hand: Any) -> None:
    state = arm.read_once()
    assert np.abs(np.asarray(state.q) - Q_HOME).max() < 0.8  # the server's home, near ours
    assert state.robot_mode == franka.RobotMode.Idle
    assert hand.read_once().width == pytest.approx(0.08, abs=1e-3)


def test_torque_control_holds_for_a_second_within_the_robots_rate_limit(
    arm: Any, hand: Any
) -> None:
    robot = FR3Robot(arm, hand, franka.Torques, config=SLOW_SERVER).start()
    try:
        start = robot.state()
        for _ in range(15):
            robot.step()
        state = robot.state()
        assert robot.fault is None, robot.fault  # the server found no torque discontinuity
        assert state.time == pytest.approx(1.0, abs=0.07)
        assert np.linalg.norm(state.ee_pose.p - start.ee_pose.p) < 2e-3
        report = robot.loop_report()
        assert report["cycles"] >= 300  # every cycle was a readOnce/writeOnce exchange
    finally:
        robot.close()
    assert robot.fault is not None and robot.fault.limit == "closed"
    assert arm.read_once().robot_mode == franka.RobotMode.Idle  # stopped in order


def test_the_gripper_moves_and_reports_its_width(hand: Any) -> None:
    assert hand.move(0.04, 0.1)
    assert hand.read_once().width == pytest.approx(0.04, abs=2e-3)
    assert hand.move(0.08, 0.1)


def test_a_reflex_on_the_robot_stops_the_loop_and_recovers(arm: Any, hand: Any) -> None:
    """A 20 Nm torque step (the rate limit bypassed): the server's controller_torque_
    discontinuity reflex reaches the loop as libfranka's ControlException, the stop latches
    with its reason, and automatic_error_recovery brings the arm back to Idle."""
    cycles = 0

    def jump(tau: list[float]) -> Any:
        nonlocal cycles
        cycles += 1
        if cycles == 100:
            tau = [t + (20.0 if j == 3 else 0.0) for j, t in enumerate(tau)]
        return franka.Torques(tau)

    robot = FR3Robot(arm, hand, jump, config=SLOW_SERVER).start()
    deadline = time.monotonic() + 10.0
    while robot.fault is None and time.monotonic() < deadline:
        robot.step()
    robot.close()
    assert robot.fault is not None and robot.fault.limit == "arm_error"
    assert "controller_torque_discontinuity" in robot.fault.detail
    arm.automatic_error_recovery()
    assert arm.read_once().robot_mode == franka.RobotMode.Idle


def test_hand_guiding_floats_the_arm_within_the_robots_rate_limit(arm: Any, hand: Any) -> None:
    """`crux demo record --cell`'s loop against the server: the zero-torque law passes the
    server's torque-rate checks, the arm floats where it was (the server compensates gravity,
    as the FR3 does), the marks close and open the fingers over the gripper's own connection,
    and the recording's end holds the pose."""
    from crux.demo import GUIDED_MARKS, guide_recording
    from skills.safety import SafetyLimits

    robot = FR3Robot(arm, hand, franka.Torques, config=SLOW_SERVER).start()
    try:
        start = robot.state().ee_pose
        calls = 0

        def operator(state: Any) -> bool:  # the start at once, then a mark every 25 periods
            nonlocal calls
            calls += 1
            return calls == 1 or calls % 25 == 0

        rows, _, marks = guide_recording(robot, SafetyLimits(), operator, None, start, start)
        assert robot.fault is None, robot.fault  # no torque discontinuity, no reflex
        assert tuple(marks) == GUIDED_MARKS and robot.gripper_error is None
        width = np.asarray(rows["width"])
        assert width[: len(width) // 4].max() > 0.06 and width.min() < 0.01  # closed, opened
        # floats, does not fall: the server's joints have no friction, so what the hold's
        # last torques set moving drifts on (3.5-14.6 mm over the recording's 6.7 s, 8 runs)
        floated = max(np.linalg.norm(np.asarray(ee[:3]) - start.p) for ee in rows["ee"])
        assert floated < 0.03
        held = robot.state().ee_pose
        for _ in range(8):
            robot.step()
        assert np.linalg.norm(robot.state().ee_pose.p - held.p) < 2e-3
    finally:
        robot.close()
    hand.move(0.08, 0.1)  # as the next test finds it
