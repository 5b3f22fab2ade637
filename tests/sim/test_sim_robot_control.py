"""SimRobot's Cartesian impedance and hybrid force control, against the real MuJoCo cell."""

from __future__ import annotations

import numpy as np
import pytest

from control.impedance import ControllerConfig
from sim.sim_robot import SimRobot, SimRobotConfig
from skills.robot import CartesianCommand, Pose, Robot

# TCP height at which the finger pads (0.0095 m beyond the TCP) touch the table top (z = 0)
PAD_BELOW_TCP = 0.0095


@pytest.fixture(scope="module")
def robot() -> SimRobot:
    return SimRobot(seed=0)


def move(robot: SimRobot, target: Pose, seconds: float, **kwargs: object) -> None:
    robot.command(CartesianCommand(target=target, **kwargs))  # type: ignore[arg-type]
    robot.run_for(seconds)


def test_is_a_robot_and_keeps_time_exact(robot: SimRobot) -> None:
    assert isinstance(robot, Robot)
    robot.reset()
    t0 = robot.state().time
    for _ in range(15):
        robot.step()
    # 15 periods of 1/15 s are exactly 1 s: 66/67 physics steps alternate
    assert robot.state().time - t0 == pytest.approx(1.0, abs=1e-9)


def test_hold_drifts_less_than_half_a_millimetre_over_5_s(robot: SimRobot) -> None:
    robot.reset()
    home = robot.state().ee_pose
    # away from home, rotated, so gravity, nullspace posture and Coriolis all matter
    target = Pose.from_xyz_rpy([0.5, 0.12, 0.2], [np.pi, 0.0, 0.4]) @ Pose()
    move(robot, target, 2.0)
    start = robot.state().ee_pose
    assert start.distance(home)[0] > 0.2
    robot.command(CartesianCommand.hold(robot.state()))
    worst = 0.0
    for _ in range(75):  # 5 s
        robot.step()
        worst = max(worst, robot.state().ee_pose.distance(start)[0])
    assert worst < 0.5e-3


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_cartesian_step_of_5_cm_settles_without_overshoot(robot: SimRobot, axis: int) -> None:
    """Bound: overshoot < 1 mm (2 % of the step), within 1 mm of the target after 1.5 s."""
    robot.reset()
    s0 = robot.state().ee_pose
    step = np.zeros(3)
    step[axis] = 0.05
    target = Pose(s0.p + step, s0.q)
    robot.command(CartesianCommand(target=target))
    progress = []
    for _ in range(30):  # 2 s
        robot.step()
        progress.append((robot.state().ee_pose.p - s0.p)[axis])
    progress = np.array(progress)
    assert progress.max() - 0.05 < 1e-3
    assert progress[:3].max() < 0.04  # it moves at a finite speed, not a jump
    assert abs(progress[22] - 0.05) < 1e-3  # 1.5 s
    assert robot.state().ee_pose.distance(target)[1] < 0.01  # orientation held meanwhile


def press_table(
    robot: SimRobot, xy: tuple[float, float], stiffness: float = 600.0, approach_s: float = 2.0
) -> Pose:
    """Move over the table, then down at 2 cm/s until the tared F/T sees contact."""
    robot.reset()
    above = Pose.from_xyz_rpy([*xy, 0.05], [np.pi, 0.0, 0.0])
    k = np.array([stiffness] * 3 + [30.0] * 3)
    move(robot, above, approach_s, stiffness=k)
    p = above.p.copy()
    for _ in range(60):
        p[2] -= 0.02 * robot.period
        robot.command(CartesianCommand(target=Pose(p, above.q), stiffness=k))
        robot.step()
        if abs(robot.state().wrench[2]) > 3.0:
            return robot.state().ee_pose
    raise AssertionError("no contact with the table")


def test_force_mode_tracks_minus_10_newton_on_the_table(robot: SimRobot) -> None:
    contact = press_table(robot, (0.5, -0.1))
    assert contact.p[2] == pytest.approx(PAD_BELOW_TCP, abs=2e-3)
    cmd = CartesianCommand(
        target=contact, force_axes=(2,), wrench=np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
    )
    robot.command(cmd)
    fz, xy = [], []
    for _ in range(45):  # 3 s
        robot.step()
        s = robot.state()
        fz.append(s.wrench[2])
        xy.append(np.linalg.norm(s.ee_pose.p[:2] - contact.p[:2]))
    fz = np.array(fz[5:])  # after 1/3 s
    assert np.all(np.abs(fz + 10.0) < 1.0), fz
    assert max(xy) < 1e-3  # x, y stay position-controlled


def test_force_damping_caps_how_fast_a_pressed_axis_gives_way(robot: SimRobot) -> None:
    # A press with nothing below (a peg that found its hole) accelerates until the damping
    # balances the force: 10 N over the controller's 100 N s/m sinks at ~10 cm/s, over
    # 500 N s/m at most 2 cm/s (10 N / 500 N s/m).
    def sink_speed(force_damping: np.ndarray | None) -> float:
        start = Pose(np.array([0.45, 0.0, 0.35]), np.array([0.0, 1.0, 0.0, 0.0]))
        move(robot, start, 1.5)
        cmd = CartesianCommand(
            target=start,
            force_axes=(2,),
            wrench=np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0]),
            force_damping=force_damping,
        )
        robot.command(cmd)
        robot.run_for(0.3)  # past the transient
        z0 = robot.state().ee_pose.p[2]
        robot.run_for(0.5)
        return float(z0 - robot.state().ee_pose.p[2]) / 0.5

    default = sink_speed(None)
    damped = sink_speed(np.array([0.0, 0.0, 500.0, 0.0, 0.0, 0.0]))
    assert damped == pytest.approx(0.02, rel=0.15)  # a damper, not a stop
    assert default == pytest.approx(0.1, rel=0.15)
    with pytest.raises(ValueError, match="force_damping must be finite and >= 0"):
        CartesianCommand(target=Pose.identity(), force_damping=np.full(6, -1.0))


def test_force_mode_in_a_rotated_task_frame(robot: SimRobot) -> None:
    """The force axis is the task frame's z; here the task frame is the (z-down) TCP frame."""
    contact = press_table(robot, (0.45, 0.1))
    cmd = CartesianCommand(
        target=contact,
        force_axes=(2,),
        wrench=np.array([0.0, 0.0, 8.0, 0.0, 0.0, 0.0]),  # +8 N along TCP z = down
        task_frame=contact,
    )
    robot.command(cmd)
    robot.run_for(1.5)
    assert robot.state().wrench[2] == pytest.approx(-8.0, abs=1.0)


@pytest.mark.parametrize(
    ("stiffness", "config", "expected"),
    [(600.0, ControllerConfig(), 60.0), (2500.0, ControllerConfig.precise(), 25.0)],
)
def test_error_clip_bounds_the_push(
    stiffness: float, config: ControllerConfig, expected: float
) -> None:
    """A target 0.3 m inside the table pushes with K x max_error, not K x 0.3 m."""
    robot = SimRobot(seed=0, config=SimRobotConfig(controller=config))
    contact = press_table(robot, (0.5, 0.0), stiffness, approach_s=4.0)
    deep = Pose(contact.p - [0.0, 0.0, 0.3], contact.q)
    k = np.array([stiffness] * 3 + [200.0] * 3)
    move(robot, deep, 1.0, stiffness=k)
    assert robot.state().wrench[2] == pytest.approx(-expected, rel=0.05)


def test_torques_stay_within_the_fr3_limits(robot: SimRobot) -> None:
    robot.reset()
    far = Pose.from_xyz_rpy([0.8, 0.4, 0.0], [np.pi, 0.4, 1.2])
    k = np.array([5000.0] * 3 + [400.0] * 3)
    robot.command(CartesianCommand(target=far, stiffness=k, damping=np.zeros(6)))
    tau_max = np.array([87.0] * 4 + [12.0] * 3)
    peak = np.zeros(7)
    for _ in range(10):
        robot.step()
        peak = np.maximum(peak, np.abs(robot.data.qfrc_actuator[:7]))
    assert np.all(peak <= tau_max + 1e-9)
    assert np.any(peak >= tau_max - 1e-6)  # the command really asked for more


@pytest.mark.parametrize(
    "target",
    [
        Pose.from_xyz_rpy([0.6, 0.3, 0.1], [np.pi, 0.0, 0.0]),  # 0.45 m/s, clipped most of the way
        Pose.from_xyz_rpy([0.3, -0.3, 0.4], [np.pi, 0.3, 0.5]),  # translation and rotation
    ],
)
def test_linearised_law_follows_the_law_evaluated_every_step(target: Pose) -> None:
    """The MuJoCo-side law is re-linearised only when the TCP has moved; compare it with the
    same law re-linearised at every 1 ms step (the reference) on a large, fast move."""

    def trajectory(relinearise_after: tuple[float, float]) -> np.ndarray:
        config = SimRobotConfig(controller=ControllerConfig(relinearise_after=relinearise_after))
        robot = SimRobot(seed=0, config=config)
        robot.command(CartesianCommand(target=target))
        path = []
        for _ in range(45):
            robot.step()
            path.append(robot.state().ee_pose.p)
        assert robot.state().ee_pose.distance(target)[0] < 1e-3  # both get there
        return np.array(path)

    reference = trajectory((1e-12, 1e-12))
    assert np.abs(trajectory(ControllerConfig().relinearise_after) - reference).max() < 1e-3
