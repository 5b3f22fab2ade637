"""The FR3 backend's own code (loop, law, rate limit, stops) driving the stand-in plant: the
simulated cell behind pylibfranka's shapes (fr3/standin.py)."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

from fr3.robot import FR3Robot, LoopConfig
from fr3.standin import Duration, StandinArm, StandinControl, standin_robot
from sim.sim_robot import SimRobot
from skills.robot import CartesianCommand, Pose, Robot
from skills.safety import SafeRobot, SafetyLimits


@pytest.fixture(scope="module")
def sim() -> SimRobot:
    return SimRobot(seed=0)


@pytest.fixture
def fresh(sim: SimRobot) -> SimRobot:
    sim.reset(0)
    return sim


@pytest.fixture
def backend() -> Iterator[Callable[..., FR3Robot]]:
    """standin_robot, each robot it made closed after the test (its signal handlers back)."""
    made: list[FR3Robot] = []

    def make(sim: SimRobot, config: LoopConfig | None = None, **kw: Any) -> FR3Robot:
        made.append(standin_robot(sim, config, **kw))
        return made[-1]

    yield make
    for robot in reversed(made):
        robot.close()


def test_tracks_a_move_like_the_simulated_cell(fresh: SimRobot, backend: Any) -> None:
    robot = backend(fresh)
    as_protocol: Robot = robot  # mypy checks the protocol, isinstance the methods
    assert isinstance(as_protocol, Robot)
    home = robot.state().ee_pose
    target = Pose(home.p + [0.05, -0.1, -0.1], home.q)
    robot.command(CartesianCommand(target=target))
    for _ in range(30):
        robot.step()
    state = robot.state()
    assert state.time == pytest.approx(2.0, abs=1e-9)  # 30 periods, 66/67 cycles each
    assert np.linalg.norm(state.ee_pose.p - target.p) < 1e-3
    assert np.linalg.norm(state.ctrl_error[:3]) < 1e-3
    # the plant agrees: the backend's pinocchio TCP is the simulator's, as read one cycle
    # (1 ms) before the plant's last step
    assert state.ee_pose.distance(fresh.state().ee_pose)[0] < 1e-6
    report = robot.loop_report()
    assert report["cycles"] == 2000
    # the step is the moving reference's error for a period, then the reference is still
    assert report["tracking_moving_mm"]["max"] == pytest.approx(150.0, abs=0.5)
    assert report["tracking_still_mm"]["p50"] < 1.0
    assert np.isnan(report["tracking_force_mm"]["max"])  # no force-mode cycle


def test_the_tracking_error_says_lag_while_the_reference_slides_and_accuracy_at_rest(
    fresh: SimRobot, backend: Any
) -> None:
    """A move's reference at 0.1 m/s, as skills/motion.py slides it once a period: the
    compliant law lags it by centimetres (by design); once it is still the TCP settles on it;
    a press's force axis is no error (the law does not act on it)."""
    robot = backend(fresh)
    home = robot.state().ee_pose
    goal = Pose(home.p + [0.0, 0.0, -0.1], home.q)
    for i in range(1, 16):  # 0.1 m in 1 s
        robot.command(CartesianCommand(target=home.interpolate(goal, i / 15)))
        robot.step()
    for _ in range(15):  # settle on it for 1 s, commanding the same target as the move does
        robot.command(CartesianCommand(target=goal))
        robot.step()
    below = Pose(goal.p - [0.0, 0.0, 0.05], goal.q)  # 5 cm into the force axis
    wrench = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    for _ in range(5):
        robot.command(CartesianCommand(target=below, force_axes=(2,), wrench=wrench))
        robot.step()
    report = robot.loop_report()
    moving, still, force = (report[f"tracking_{k}_mm"] for k in ("moving", "still", "force"))
    assert 15.0 < moving["p50"] < 30.0  # the lag, about 2 v sqrt(Lambda / K): no slow arm
    assert still["p50"] < 2.0 and still["max"] < moving["max"]  # settled, after the lag decays
    assert force["max"] < 1.0  # 50 mm below on z, force-controlled: not an error of the law


def test_a_missed_cycle_stops_the_arm_and_the_envelope_adopts_it(
    fresh: SimRobot, backend: Any
) -> None:
    robot = backend(fresh)
    arm = robot.arm
    assert isinstance(arm, StandinArm)
    ctl = robot._ctl
    assert isinstance(ctl, StandinControl)
    read = ctl.readOnce
    reads = 0

    def late() -> tuple[Any, Duration]:
        nonlocal reads
        reads += 1
        state, dt = read()
        return state, Duration(0.003) if reads == 500 else dt

    ctl.readOnce = late  # type: ignore[method-assign]
    safe = SafeRobot(robot, SafetyLimits())
    gripper_target = float(fresh.data.ctrl[fresh.model.actuator("fr3_gripper").id])
    home = robot.state().ee_pose
    safe.command(CartesianCommand(target=Pose(home.p + [0.0, 0.0, -0.2], home.q)))
    for _ in range(15):
        safe.step()
    assert safe.stop is not None and safe.stop.limit == "missed_cycle"
    assert "3.0 ms between states" in safe.stop.detail
    assert arm.stops == 1 and not arm.controlling
    assert robot.stats.cycles == 500 + 200  # the stop's hold decelerates 0.2 s, then stops
    # the hold decelerated the TCP from ~0.3 m/s
    assert np.linalg.norm(robot.state().ee_twist[:3]) < 0.03
    assert fresh.data.ctrl[fresh.model.actuator("fr3_gripper").id] == gripper_target


def test_after_a_lost_cycle_the_torque_holds_for_one(fresh: SimRobot, backend: Any) -> None:
    """A state 2 ms after the last: the command answering it repeats the torque the robot
    reports (the late one may not be the robot's reference yet: franka-sim's reflex); the
    cycles around it move at the rate limit as before."""
    robot = backend(fresh, LoopConfig(max_cycle_s=0.01))
    ctl = robot._ctl
    assert isinstance(ctl, StandinControl)
    read, write = ctl.readOnce, ctl.writeOnce
    sent: list[tuple[bool, np.ndarray, np.ndarray]] = []  # (lost, reported, written)
    reads = 0

    def late() -> tuple[Any, Duration]:
        nonlocal reads
        reads += 1
        state, dt = read()
        lost = reads in (5, 6)  # in the move's first 19 cycles, all at the rate limit
        sent.append((lost, np.asarray(state.tau_J_d), np.zeros(7)))
        return state, Duration(0.002) if lost else dt

    def record(torques: Any) -> None:
        sent[-1] = (sent[-1][0], sent[-1][1], np.asarray(torques.tau_J))
        write(torques)

    ctl.readOnce, ctl.writeOnce = late, record  # type: ignore[method-assign]
    home = robot.state().ee_pose
    robot.command(CartesianCommand(target=Pose(home.p + [0.0, 0.0, -0.2], home.q)))
    for _ in range(8):
        robot.step()
    assert robot.fault is None and len(sent) > 20
    step = 1000.0 * 0.99 * 1e-3
    for lost, reported, written in sent:
        if lost:
            np.testing.assert_array_equal(written, reported)
        else:
            assert np.abs(written - reported).max() <= step + 1e-9
    for _, reported, written in sent[6:12]:  # and after them at the limit again
        assert np.abs(written - reported).max() == pytest.approx(step)


def test_a_reflex_from_the_connection_stops_the_arm(fresh: SimRobot, backend: Any) -> None:
    """Pressing the fingers into the table: a joint's external torque beyond the cell's
    upper collision threshold aborts the control like libfranka's reflex."""
    from fr3.robot import CollisionBehavior

    low = CollisionBehavior(upper_torque=(5.0,) * 7)
    robot = backend(fresh, LoopConfig(collision=low))
    home = robot.state().ee_pose
    robot.command(CartesianCommand(target=Pose([home.p[0], home.p[1], -0.05], home.q)))
    for _ in range(60):
        robot.step()
    assert robot.fault is not None and robot.fault.limit == "arm_error"
    assert "reflex" in robot.fault.detail


@pytest.mark.live_loop  # the loop in its thread on the wall clock
def test_the_stale_state_of_a_stuck_loop_stops_the_arm() -> None:
    """A connection that stops answering (the loop's thread is stuck in readOnce): step()
    waits at most a period plus stale_after_s, then latches the stop."""
    sim = SimRobot(seed=0)
    robot = threaded(sim, handle_signals=False)
    stuck = threading.Event()
    ctl = robot._ctl
    assert isinstance(ctl, StandinControl)
    read = ctl.readOnce

    def maybe_stuck() -> tuple[Any, Duration]:
        if stuck.is_set():
            time.sleep(1.0)
        return read()

    ctl.readOnce = maybe_stuck  # type: ignore[method-assign]
    try:
        robot.step()
        assert robot.fault is None
        stuck.set()
        t0 = time.monotonic()
        robot.step()
        assert robot.fault is not None and robot.fault.limit == "stale_state"
        assert time.monotonic() - t0 < robot.period + robot.config.stale_after_s + 0.05
    finally:
        stuck.clear()
        robot.close()
        sim.close()


def threaded(sim: SimRobot, **config: Any) -> FR3Robot:
    """The loop in its thread against the plant's wall-clock ticks; a missed cycle on this
    shared machine is not what these tests are about (the lock-step test above is)."""
    return standin_robot(sim, LoopConfig(max_cycle_s=1.0, **config), realtime=True)


@pytest.mark.live_loop  # the loop in its thread on the wall clock
def test_sigterm_stops_in_a_controlled_way_without_opening_the_gripper() -> None:
    sim = SimRobot(seed=0)
    sim.gripper(0.03, 20.0)  # a grasp the stop must keep
    robot = threaded(sim)
    try:
        home = robot.state().ee_pose
        robot.command(CartesianCommand(target=Pose(home.p + [0.0, 0.15, -0.15], home.q)))
        for _ in range(3):
            robot.step()
        at_signal = robot.state()
        assert np.linalg.norm(at_signal.ee_twist[:3]) > 0.05  # on its way
        os.kill(os.getpid(), signal.SIGTERM)  # the handler runs between bytecodes, here
        time.sleep(0.01)
        assert robot.fault is not None and robot.fault.limit == "signal"
        assert "SIGTERM" in robot.fault.detail
        robot._thread.join(timeout=2.0)  # type: ignore[union-attr]
        assert not robot._running and robot.arm.stops == 1  # type: ignore[attr-defined]
        stopped = robot.state().ee_pose.p
        # held near where the signal came, far short of the target it was moving to
        assert np.linalg.norm(stopped - at_signal.ee_pose.p) < 0.05
        assert np.linalg.norm(stopped - (home.p + [0.0, 0.15, -0.15])) > 0.1
        assert float(sim.data.ctrl[sim.model.actuator("fr3_gripper").id]) == 0.03
    finally:
        robot.close()
        sim.close()
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # handlers put back


@pytest.mark.live_loop  # the loop in its thread on the wall clock
def test_a_paused_tree_holds_the_pose_on_a_running_robot() -> None:
    """No step() (a breakpoint) for pause_hold_s: the loop holds where the arm is, though
    the last command pointed 0.3 m away; the next command resumes."""
    sim = SimRobot(seed=0)
    robot = threaded(sim, handle_signals=False, pause_hold_s=0.05)
    try:
        home = robot.state().ee_pose
        far = Pose(home.p + [0.0, 0.0, -0.3], home.q)
        robot.command(CartesianCommand(target=far))
        time.sleep(0.6)  # paused: the wall clock runs on, the robot's too
        held = robot.state().ee_pose.p
        time.sleep(0.2)
        still = robot.state().ee_pose.p
        assert np.linalg.norm(held - home.p) < 0.03  # unheld, it would be ~0.2 m down by now
        assert np.linalg.norm(still - held) < 0.005
        robot.command(CartesianCommand(target=far))
        for _ in range(30):
            robot.step()
        assert np.linalg.norm(robot.state().ee_pose.p - far.p) < 0.01
        assert robot.loop_report()["period_ms"]["p50"] >= 0.9  # paced by the plant's ticks
    finally:
        robot.close()
        sim.close()


def test_lock_step_gives_the_same_trajectory_for_the_same_start(
    sim: SimRobot, backend: Any
) -> None:
    """A seed gives the same trial through the backend: nothing in the loop reads a clock."""
    runs = []
    for _ in range(2):
        sim.reset(3)
        robot = backend(sim)
        home = robot.state().ee_pose
        robot.command(CartesianCommand(target=Pose(home.p + [0.03, 0.05, -0.08], home.q)))
        for _ in range(10):
            robot.step()
        runs.append(sim.data.qpos.copy())
    np.testing.assert_array_equal(runs[0], runs[1])


def test_the_envelope_refuses_what_it_refuses_in_the_sim(fresh: SimRobot, backend: Any) -> None:
    safe = SafeRobot(backend(fresh), SafetyLimits())
    home = safe.state().ee_pose
    safe.command(CartesianCommand(target=Pose([1.2, 0.0, 0.3], home.q)))  # outside the box
    assert safe.stop is not None and safe.stop.limit == "command_workspace"
    safe.step()
    assert np.linalg.norm(safe.state().ee_pose.p - home.p) < 1e-3  # held where it was
