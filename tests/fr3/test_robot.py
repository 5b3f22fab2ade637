"""fr3/robot.py's pure parts: the torque rate limit that keeps a late command from reading as a
torque discontinuity (the loop itself: test_standin.py, test_franka_sim.py)."""

from __future__ import annotations

import numpy as np

from fr3.robot import limit_rate

STEP = 0.99  # Nm per cycle: 1000 Nm/s at the 0.99 margin


def test_in_step_with_the_robot_it_is_limitrate() -> None:
    """Reported and sent agree (a robot that keeps time, the stand-in): +-step from them."""
    here = np.array([0.0, 1.0, -2.0])
    want = np.array([5.0, 1.2, -9.0])
    np.testing.assert_allclose(limit_rate(want, here, here, STEP, False), [0.99, 1.2, -2.99])
    np.testing.assert_allclose(limit_rate(want, here, None, STEP, False), [0.99, 1.2, -2.99])


def test_a_late_command_keeps_the_next_within_a_step_of_both() -> None:
    """franka-sim's case: it reports a late command applied (0.99) that its rate check has not
    taken as the reference (our last write, 0): 1.98 would read 1980 Nm/s there."""
    reported, sent = np.array([0.99, -0.99]), np.array([0.0, 0.0])
    out = limit_rate(np.array([3.0, -3.0]), reported, sent, STEP, False)
    np.testing.assert_allclose(out, [0.99, -0.99])
    assert np.all(np.abs(out - reported) <= STEP) and np.all(np.abs(out - sent) <= STEP)
    far = limit_rate(np.array([9.0]), np.array([3.0]), np.array([0.0]), STEP, False)
    np.testing.assert_allclose(far, [1.5])  # no torque is a step from both: the midpoint


def test_after_a_lost_cycle_the_reported_torque() -> None:
    reported = np.array([0.5, -0.2])
    out = limit_rate(np.array([3.0, 3.0]), reported, np.array([0.0, 0.0]), STEP, True)
    np.testing.assert_array_equal(out, reported)
    assert out is not reported
