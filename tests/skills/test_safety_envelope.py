"""The safety envelope on the real simulated cell: refused commands, state limits, the hold
after a stop, the watchdog; and the pure checks on hand-made states."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from sim.controller import ARM_JOINTS
from sim.sim_robot import SimRobot
from skills.robot import CartesianCommand, Pose, RobotState
from skills.safety import SafeRobot, SafetyLimits, check_state, envelope_of

HOLD_TICKS = 15  # one second at 15 Hz


@pytest.fixture(scope="module")
def sim() -> Iterator[SimRobot]:
    robot = SimRobot(None, seed=0)  # the bare arm over the table: fastest real cell
    yield robot
    robot.close()


def _safe(sim: SimRobot, **limits: object) -> SafeRobot:
    sim.reset(0)
    joint_range = sim.model.jnt_range[[sim.model.joint(j).id for j in ARM_JOINTS]]
    return SafeRobot(sim, SafetyLimits.model_validate(limits), joint_range)


def _drift_after(robot: SafeRobot, ticks: int = HOLD_TICKS) -> float:
    """How far the TCP moves in `ticks` periods (m)."""
    start = robot.state().ee_pose.p.copy()
    for _ in range(ticks):
        robot.step()
    return float(np.linalg.norm(robot.state().ee_pose.p - start))


def _press(robot: SafeRobot, fz: float) -> CartesianCommand:
    return CartesianCommand(
        target=robot.state().ee_pose, force_axes=(2,), wrench=np.array([0, 0, fz, 0, 0, 0])
    )


def test_a_1e9_newton_press_is_refused_and_the_robot_holds(sim: SimRobot) -> None:
    robot = _safe(sim)
    robot.step()
    robot.command(_press(robot, -1e9))
    stop = robot.stop
    assert stop is not None and stop.limit == "command_force"
    assert stop.value == pytest.approx(1e9) and stop.bound == 150.0
    assert "1e+09 N > 150 N" in stop.detail and stop.time == pytest.approx(robot.state().time)
    assert _drift_after(robot) < 1e-3
    assert [e.kind for e in robot.events] == ["stop"]


@pytest.mark.parametrize(
    ("target", "limit", "text"),
    [
        (np.array([np.nan, 0.0, 0.3]), "command_not_finite", "target [nan"),
        (np.array([0.4, 0.0, -0.3]), "command_workspace", "z = -0.3 m < workspace min -0.01 m"),
        (np.array([2.0, 0.0, 0.3]), "command_workspace", "x = 2 m > workspace max 0.85 m"),
    ],
)
def test_a_broken_or_outside_target_is_refused(
    sim: SimRobot, target: np.ndarray, limit: str, text: str
) -> None:
    robot = _safe(sim)
    before = robot.state().ee_pose
    robot.command(CartesianCommand(target=Pose(target, before.q)))
    assert robot.stop is not None and robot.stop.limit == limit
    assert text in robot.stop.detail
    assert _drift_after(robot) < 1e-3


def test_after_a_stop_commands_and_gripper_moves_are_ignored(sim: SimRobot) -> None:
    robot = _safe(sim)
    robot.command(_press(robot, -1e9))
    start = robot.state()
    robot.command(CartesianCommand(target=Pose(start.ee_pose.p + [0.0, 0.0, 0.1], start.ee_pose.q)))
    robot.gripper(0.0, 40.0)
    for _ in range(HOLD_TICKS):
        robot.step()
    s = robot.state()
    assert np.linalg.norm(s.ee_pose.p - start.ee_pose.p) < 1e-3
    assert s.gripper_width == pytest.approx(start.gripper_width, abs=1e-4)


def test_a_too_fast_move_is_stopped_by_the_speed_limit_and_comes_to_rest(sim: SimRobot) -> None:
    robot = _safe(sim, max_speed=0.05)
    s = robot.state()
    robot.command(CartesianCommand(target=Pose(s.ee_pose.p + [0.0, 0.1, 0.0], s.ee_pose.q)))
    for _ in range(30):
        robot.step()
        if robot.stop is not None:
            break
    stop = robot.stop
    assert stop is not None and stop.limit == "speed"
    assert stop.value > 0.05 and stop.bound == 0.05
    for _ in range(2 * HOLD_TICKS):  # brakes to a halt where it stopped
        robot.step()
    assert _drift_after(robot) < 1e-3
    assert np.linalg.norm(robot.state().ee_twist[:3]) < 0.01


def test_pressing_on_the_table_past_the_force_limit_stops_on_the_measured_force(
    sim: SimRobot,
) -> None:
    robot = _safe(sim, max_force=20.0, workspace={"min": (0.15, -0.5, -0.3)})
    s = robot.state()
    down = Pose(np.array([0.5, 0.0, 0.02]), s.ee_pose.q)
    robot.command(CartesianCommand(target=down))  # reach just above the table
    for _ in range(45):
        robot.step()
    assert robot.stop is None
    robot.command(CartesianCommand(target=Pose(np.array([0.5, 0.0, -0.05]), s.ee_pose.q)))
    for _ in range(60):  # impedance 600 N/m towards 5 cm under the table top: ~40 N
        robot.step()
        if robot.stop is not None:
            break
    stop = robot.stop
    assert stop is not None and stop.limit == "force", stop
    assert 20.0 < stop.value < 60.0
    for _ in range(HOLD_TICKS):
        robot.step()
    assert np.linalg.norm(robot.state().wrench[:3]) < 20.0  # the hold let go of the press


def test_the_watchdog_holds_when_commands_stop_and_resumes_on_the_next(sim: SimRobot) -> None:
    robot = _safe(sim, watchdog_periods=5)
    s = robot.state()
    goal = Pose(s.ee_pose.p + [0.0, 0.0, 0.05], s.ee_pose.q)
    robot.command(CartesianCommand(target=goal))
    for _ in range(4):
        robot.step()
    assert not robot.holding
    robot.step()  # the fifth period without a command
    assert robot.holding and robot.stop is None
    held = robot.state().ee_pose.p.copy()
    assert np.linalg.norm(held - goal.p) > 0.01  # it did not go on to the old goal ...
    for _ in range(2 * HOLD_TICKS):
        robot.step()
    assert np.linalg.norm(robot.state().ee_pose.p - held) < 2e-3  # ... it held short of it
    robot.command(CartesianCommand(target=goal))
    assert not robot.holding
    for _ in range(2 * HOLD_TICKS):
        robot.step()
    assert np.linalg.norm(robot.state().ee_pose.p - goal.p) < 4e-3  # impedance sag ~3 mm
    # 30 more periods without a command: it held again (5 periods after the resume)
    assert [e.kind for e in robot.events] == ["watchdog_hold", "watchdog_resume", "watchdog_hold"]


def test_the_envelope_is_found_through_wrappers_and_forwards_the_rest(sim: SimRobot) -> None:
    robot = _safe(sim)
    assert envelope_of(robot) is robot and envelope_of(sim) is None
    assert robot.ground_truth is sim.ground_truth  # not part of the protocol: the inner's
    assert robot.period == sim.period and robot.cameras == sim.cameras


def _state(**changes: object) -> RobotState:
    base = {
        "time": 1.0,
        "q": np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]),
        "dq": np.zeros(7),
        "ee_pose": Pose(np.array([0.4, 0.0, 0.3])),
        "ee_twist": np.zeros(6),
        "wrench": np.zeros(6),
        "gripper_width": 0.08,
        "gripper_grasping": False,
        "ctrl_error": np.zeros(6),
    }
    return RobotState(**{**base, **changes})  # type: ignore[arg-type]


JOINTS = np.array([[-2.7, 2.7], [-1.7, 1.7], [-2.9, 2.9], [-3.0, -0.15], [-2.8, 2.8],
                   [0.54, 4.5], [-3.0, 3.0]])  # fmt: skip


@pytest.mark.parametrize(
    ("changes", "limit"),
    [
        ({"wrench": np.array([0, 0, np.nan, 0, 0, 0])}, "sensor_not_finite"),
        ({"wrench": np.array([0, 0, -151.0, 0, 0, 0])}, "force"),
        ({"wrench": np.array([0, 0, 0, 16.0, 0, 0])}, "torque"),
        ({"ee_pose": Pose(np.array([0.4, 0.6, 0.3]))}, "workspace"),
        ({"q": np.array([0.0, -0.785, 0.0, -0.16, 0.0, 1.571, 0.785])}, "joint_margin"),
        ({"ee_twist": np.array([1.1, 0, 0, 0, 0, 0])}, "speed"),
        ({"ee_twist": np.array([0, 0, 0, 0, 0, 3.5])}, "angular_speed"),
    ],
)
def test_each_state_limit_is_named(changes: dict, limit: str) -> None:
    assert check_state(SafetyLimits(), _state(), None, JOINTS) is None
    stop = check_state(SafetyLimits(), _state(**changes), None, JOINTS)
    assert stop is not None and stop.limit == limit and stop.time == 1.0


def test_acceleration_is_the_twist_change_over_the_period() -> None:
    before = _state(time=1.0, ee_twist=np.zeros(6))
    after = _state(time=1.0 + 1 / 15, ee_twist=np.array([0.5, 0, 0, 0, 0, 0]))  # 7.5 m/s^2
    assert check_state(SafetyLimits(max_accel=8.0), after, before, JOINTS) is None
    stop = check_state(SafetyLimits(max_accel=7.0), after, before, JOINTS)
    assert stop is not None and stop.limit == "accel" and stop.value == pytest.approx(7.5)
