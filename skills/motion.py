"""Smooth Cartesian moves: checked with IK before they start, then tracked tick by tick.

The target slides from the current TCP pose to the goal along a straight line (and slerp)
with a smoothstep time law, so velocity is zero at both ends; after the last step the skill
waits until the TCP is within tolerance (the impedance controller lags the target). A goal
that IK cannot reach within the joint limits fails before anything moves.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from skills.robot import CartesianCommand, Pose, Robot
from skills.skill import RUNNING, SUCCESS, Result, Skill, failure

if TYPE_CHECKING:  # mink loads in 0.4 s: only when a checker is built
    from skills.reach import ReachabilityChecker


class CartesianMove(Skill):
    """Move the TCP to a goal pose at a bounded speed (see module docstring)."""

    def __init__(self, robot: Robot, checker: ReachabilityChecker | None) -> None:
        super().__init__(robot)
        self.checker = checker
        self._start = self._goal = Pose()
        self._n = self._i = 0
        self._settle_left = 0
        self._error = ""

    def start(
        self,
        goal: Pose,
        speed: float = 0.1,
        turn_speed: float = 1.0,
        tolerance: float = 0.001,
        rot_tolerance: float = 0.02,
        settle_timeout: float = 2.0,
    ) -> None:
        state = self.robot.state()
        self._error = ""
        if self.checker is not None:
            reach = self.checker.check(state.q, goal)
            if not reach.ok:
                self._error = f"target {np.round(goal.p, 3).tolist()} rejected: {reach.reason}"
        self._start, self._goal = state.ee_pose, goal
        dist, angle = self._start.distance(goal)
        duration = max(dist / speed, angle / turn_speed, self.robot.period)
        self._n = int(np.ceil(duration / self.robot.period))
        self._i = 0
        self._tol = (tolerance, rot_tolerance)
        self._settle_left = int(np.ceil(settle_timeout / self.robot.period))

    @property
    def goal(self) -> Pose:
        return self._goal

    def tick(self) -> Result:
        if self._error:
            return failure(self._error)
        if self._i < self._n:
            self._i += 1
            s = self._i / self._n
            s = s * s * (3 - 2 * s)
            self.robot.command(CartesianCommand(target=self._start.interpolate(self._goal, s)))
            return RUNNING
        dp, dr = self.robot.state().ee_pose.distance(self._goal)
        if dp <= self._tol[0] and dr <= self._tol[1]:
            return SUCCESS
        self._settle_left -= 1
        if self._settle_left < 0:
            return failure(
                f"TCP stopped {dp * 1e3:.1f} mm / {np.degrees(dr):.1f} deg from the target "
                "(blocked or in contact?)"
            )
        self.robot.command(CartesianCommand(target=self._goal))
        return RUNNING
