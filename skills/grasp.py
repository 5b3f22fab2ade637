"""Gripper skills: close with a force and confirm something is held; open and confirm.

A grasp succeeds when the fingers stall on an object (`RobotState.gripper_grasping`) wider
than `min_width`; fingers that close to (almost) zero closed on nothing. The arm holds its
pose while the fingers move.
"""

from __future__ import annotations

import numpy as np

from skills.robot import CartesianCommand, Robot
from skills.skill import RUNNING, Result, Skill, failure, success


class Grasp(Skill):
    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self._ticks = 0

    def start(self, force: float, min_width: float = 0.003, timeout: float = 1.5) -> None:
        state = self.robot.state()
        self._hold = CartesianCommand.hold(state)
        self.robot.command(self._hold)
        self.robot.gripper(0.0, force)
        self._min_width = min_width
        self._left = int(np.ceil(timeout / self.robot.period))
        self._ticks = 0
        self._last = state.gripper_width

    def tick(self) -> Result:
        state = self.robot.state()
        self._ticks += 1
        self._left -= 1
        moving = abs(state.gripper_width - self._last) > 1e-4
        self._last = state.gripper_width
        if state.gripper_width < self._min_width and not moving:
            return failure(
                f"fingers closed on nothing (width {state.gripper_width * 1e3:.1f} mm "
                f"< {self._min_width * 1e3:.1f} mm)"
            )
        if state.gripper_grasping and not moving and self._ticks >= 3:
            return success(f"holding at width {state.gripper_width * 1e3:.1f} mm")
        if self._left < 0:
            return failure(f"fingers still moving at {state.gripper_width * 1e3:.1f} mm")
        self.robot.command(self._hold)
        return RUNNING


class Release(Skill):
    def start(self, width: float = 0.07, force: float = 40.0, timeout: float = 1.5) -> None:
        self._hold = CartesianCommand.hold(self.robot.state())
        self.robot.command(self._hold)
        self.robot.gripper(width, force)
        self._width = width
        self._left = int(np.ceil(timeout / self.robot.period))

    def tick(self) -> Result:
        state = self.robot.state()
        if state.gripper_width >= self._width - 0.002:
            return success(f"open at {state.gripper_width * 1e3:.1f} mm")
        self._left -= 1
        if self._left < 0:
            return failure(
                f"fingers opened only to {state.gripper_width * 1e3:.1f} mm "
                f"of {self._width * 1e3:.1f} mm (blocked?)"
            )
        self.robot.command(self._hold)
        return RUNNING
