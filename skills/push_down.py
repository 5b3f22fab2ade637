"""Push-down: press along -z with the demonstration's force to seat a part (clutch, snap-fit).

x, y and rotations hold the pose where the push starts; z is in force mode at `force` N.
SUCCESS after the F/T has read at least `fraction` of the force for `duration` s; FAILURE when
it does not within `timeout` (nothing underneath, or the part slipped in the fingers).
"""

from __future__ import annotations

import numpy as np

from skills.insert import press_command
from skills.robot import Robot
from skills.skill import RUNNING, Result, Skill, failure, success


class PushDown(Skill):
    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.peak = 0.0

    def start(
        self,
        force: float,
        duration: float = 1.0,
        timeout: float = 3.0,
        fraction: float = 0.8,
        speed: float | None = None,
    ) -> None:
        """`speed` (m/s): the most the part may sink at while pressed (a damped press, for
        parts that still have travel left); None: the controller's damping."""
        self._target = self.robot.state().ee_pose
        self._force = force
        self._speed = speed
        self._need = int(np.ceil(duration / self.robot.period))
        self._left = int(np.ceil(timeout / self.robot.period))
        self._fraction = fraction
        self._held = 0
        self.peak = 0.0

    def tick(self) -> Result:
        state = self.robot.state()
        pressed = float(-state.wrench[2])
        self.peak = max(self.peak, pressed)
        self._held = self._held + 1 if pressed >= self._fraction * self._force else 0
        if self._held >= self._need:
            return success(f"held {pressed:.1f} N for {self._need * self.robot.period:.1f} s")
        self._left -= 1
        if self._left < 0:
            need = self._fraction * self._force
            if self.peak >= need:  # it built, but never for long enough in one go
                return failure(
                    f"reached {self.peak:.1f} N but never held {need:.1f} N "
                    f"({self._fraction:.0%} of {self._force:.1f} N) for "
                    f"{self._need * self.robot.period:.1f} s on end (the part still sinking, "
                    "or bouncing?)"
                )
            return failure(
                f"pressed with at most {self.peak:.1f} N of {self._force:.1f} N "
                "(nothing underneath, or the part slipped?)"
            )
        self.robot.command(press_command(self._target, self._force, sink_speed=self._speed))
        return RUNNING
