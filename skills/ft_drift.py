"""Tare the F/T in free space and check that its bias holds still before anything relies on it.

A bias that drifts (a warming sensor, a loose cable) fakes contact: read against a tare taken
seconds earlier, the first-contact threshold trips in free space and a seat check then counts
its travel from too high. The check tares where nothing touches the tool, holds the pose for
`hold` s and measures how fast the tared reading moves: the median over the hold's ticks of
|F| / time since the tare, so a short spike (a knock, 0.1 s at 100 N aborted 11 of 100 trials
when the last reading alone was read) does not count and a steady drift does. A rate above
`max_rate` N/s fails, since no re-tare keeps up with a bias that moves during the contact
that follows.
"""

from __future__ import annotations

import math

import numpy as np

from skills.robot import CartesianCommand
from skills.skill import RUNNING, Result, Skill, failure, success


class HeldStill(Skill):
    """Holds the pose where it started for `hold` s while the subclass reads the F/T each tick."""

    def hold_for(self, hold: float) -> None:
        self._hold = CartesianCommand.hold(self.robot.state())
        self._left = max(1, math.ceil(hold / self.robot.period))

    def holding(self) -> bool:
        """Command the hold for one more tick; False once the hold is over."""
        if self._left <= 0:
            return False
        self._left -= 1
        self.robot.command(self._hold)
        return True


class DriftCheck(HeldStill):
    def start(self, hold: float, max_rate: float) -> None:
        state = self.robot.state()
        self._offset = float(np.linalg.norm(state.wrench[:3]))  # what the tare takes off
        self.robot.tare()
        self.hold_for(hold)
        self._t0 = state.time
        self._max_rate = max_rate
        self._rates: list[float] = []

    def tick(self) -> Result:
        state = self.robot.state()
        dt = state.time - self._t0
        if dt > 0.0:
            self._rates.append(float(np.linalg.norm(state.wrench[:3])) / dt)
        if self.holding():
            return RUNNING
        rate = float(np.median(self._rates)) if self._rates else 0.0
        if not rate <= self._max_rate:  # NaN readings fail too
            return failure(
                f"F/T bias drifting {rate:.2f} N/s in free space (> {self._max_rate:g} N/s; "
                f"the tare took {self._offset:.1f} N off): check the sensor before contact work"
            )
        return success(f"tared {self._offset:.2f} N off, {rate:.2f} N/s drift")


class UnloadedCheck(HeldStill):
    """After a touch, lifted clear: the tared reading must be back near zero. A bias that
    starts to move after the tare (too late for `DriftCheck`) can make `approach_until_contact`
    stop in free space; if that happens near the seated height, `seat_height` passes a part
    that is not there. With nothing touching the tool such a bias still reads what it added,
    so a reading above `max_force` (median over the hold) fails the touch. At half the touch
    threshold, at least half of the force the touch stopped at was real contact."""

    def start(self, hold: float, max_force: float) -> None:
        self.hold_for(hold)
        self._max_force = max_force
        self._forces: list[float] = []

    def tick(self) -> Result:
        self._forces.append(float(np.linalg.norm(self.robot.state().wrench[:3])))
        if self.holding():
            return RUNNING
        force = float(np.median(self._forces))
        if not force <= self._max_force:  # NaN readings fail too
            return failure(
                f"F/T reads {force:.2f} N with nothing touching the tool (> {self._max_force:g} N):"
                " the bias moved since the tare, so the last touch may have stopped in free space"
                " and its height proves nothing; check the sensor"
            )
        return success(f"unloaded: {force:.2f} N")
