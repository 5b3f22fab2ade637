"""Guarded approach: move along a direction at a slow speed until the F/T reads contact.

The F/T is tared at the start (free space, current payload), so the measured force is the
contact force. SUCCESS when |F| >= `threshold`, holding the pose where contact was felt;
FAILURE when `max_travel` is used up without contact.
"""

from __future__ import annotations

import numpy as np

from skills.robot import CartesianCommand, Pose, Robot
from skills.skill import RUNNING, Result, Skill, failure, success


class GuardedApproach(Skill):
    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.travelled = 0.0

    def start(
        self,
        direction: np.ndarray,
        speed: float,
        threshold: float,
        max_travel: float,
        tare: bool = True,
    ) -> None:
        d = np.asarray(direction, dtype=float)
        self._dir = d / np.linalg.norm(d)
        self._step = speed * self.robot.period
        self._threshold = threshold
        self._max_travel = max_travel
        if tare:
            self.robot.tare()
        state = self.robot.state()
        self._origin = state.ee_pose
        self.travelled = 0.0
        self.force = 0.0

    def tick(self) -> Result:
        state = self.robot.state()
        self.force = float(np.linalg.norm(state.wrench[:3]))
        if self.force >= self._threshold:
            self.robot.command(CartesianCommand.hold(state))
            moved = float(np.dot(state.ee_pose.p - self._origin.p, self._dir))
            return success(f"contact at {self.force:.1f} N after {moved * 1e3:.1f} mm")
        if self.travelled >= self._max_travel:
            self.robot.command(CartesianCommand.hold(state))
            return failure(
                f"no contact within {self._max_travel * 1e3:.0f} mm "
                f"(|F| = {self.force:.1f} N < {self._threshold:.1f} N)"
            )
        self.travelled = min(self.travelled + self._step, self._max_travel)
        target = Pose(self._origin.p + self.travelled * self._dir, self._origin.q)
        self.robot.command(CartesianCommand(target=target))
        return RUNNING
