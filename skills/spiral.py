"""Spiral search: the classic fallback after a failed insert.

Pressing along -z in force mode, the x-y target follows an Archimedean spiral r = pitch *
theta / 2 pi around the start at a constant path speed; when the part finds the opening it
drops, and the search succeeds when `SeatCheck` says seated: stalled under the press force,
part still held, and `seat_travel` below where the search started (parts that click) or,
without `seat_travel`, within `epsilon` of the goal height. FAILURE when the spiral passes
`max_radius` first.
"""

from __future__ import annotations

import numpy as np

from skills.insert import SeatCheck, press_command
from skills.robot import Pose, Robot
from skills.skill import RUNNING, Result, Skill, failure, success


class SpiralSearch(Skill):
    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.radius = 0.0

    def start(
        self,
        goal: Pose,
        force: float,
        pitch: float = 0.0005,
        max_radius: float = 0.003,
        speed: float = 0.005,
        epsilon: float = 0.0005,
        seat_travel: float | None = None,
    ) -> None:
        state = self.robot.state()
        self._centre = np.r_[goal.p[:2], goal.p[2]]
        self._q = goal.q
        self._goal_z = goal.p[2]
        self._force = force
        self._pitch, self._max_radius = pitch, max_radius
        self._ds = speed * self.robot.period
        self._theta = 0.0
        self.radius = 0.0
        # Already pressing on the part below: travel counts from here.
        self._seat = SeatCheck(
            goal.p[2], epsilon, force, 0.0, seat_travel, contact_z=float(state.ee_pose.p[2])
        )

    def tick(self) -> Result:
        state = self.robot.state()
        above = float(state.ee_pose.p[2] - self._goal_z)
        if self._seat.update(state):
            return success(f"found the opening {self.radius * 1e3:.1f} mm from the start")
        if self.radius > self._max_radius:
            return failure(
                f"no opening within {self._max_radius * 1e3:.1f} mm "
                f"(still {above * 1e3:.1f} mm above the goal)"
            )
        k = self._pitch / (2 * np.pi)
        self._theta += self._ds / max(k * self._theta, k * np.pi)
        self.radius = k * self._theta
        offset = self.radius * np.array([np.cos(self._theta), np.sin(self._theta), 0.0])
        self.robot.command(press_command(Pose(self._centre + offset, self._q), self._force))
        return RUNNING
