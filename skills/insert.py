"""Planned insertion (the MP & PE baseline) under hybrid force-position control.

The goal TCP pose comes from the pose estimates (target object pose, demonstrated insert
waypoint, grasp offset). x, y and the rotations are impedance-controlled onto the goal; z
descends at `speed` until the F/T reads contact (|F_z| > `contact_force`), then switches to
force mode and presses with `force` N along -z (notes/sim.md: 2 cm/s, 3 N, 10 N); it also
switches once the descending target is 2 mm past the goal (a soft contact the impedance alone
would press with less than `contact_force`). SUCCESS once
the TCP is within `epsilon` of the goal height (from the robot's own kinematics, not ground
truth); FAILURE when it is still above it after `timeout` (jammed, misaligned, on the rim).
"""

from __future__ import annotations

import numpy as np

from skills.robot import CartesianCommand, Pose, Robot
from skills.skill import RUNNING, Result, Skill, failure, success

SETTLED_TICKS = 3  # ticks within epsilon before declaring success


def press_command(target: Pose, force: float) -> CartesianCommand:
    """Impedance on x, y and rotations towards `target`; force mode pressing `force` along -z."""
    return CartesianCommand(
        target=target, force_axes=(2,), wrench=np.array([0.0, 0.0, -force, 0.0, 0.0, 0.0])
    )


class PlannedInsert(Skill):
    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.pressing = False

    def start(
        self,
        goal: Pose,
        force: float,
        speed: float = 0.02,
        contact_force: float = 3.0,
        epsilon: float = 0.0005,
        timeout: float = 4.0,
    ) -> None:
        self._goal = goal
        self._force = force
        self._dz = speed * self.robot.period
        self._contact = contact_force
        self._eps = epsilon
        self._left = int(np.ceil(timeout / self.robot.period))
        self._timeout = timeout
        self._z = self.robot.state().ee_pose.p[2]
        self._within = 0
        self.pressing = False

    def tick(self) -> Result:
        state = self.robot.state()
        above = float(state.ee_pose.p[2] - self._goal.p[2])
        if above <= self._eps:
            self._within += 1
            if self._within >= SETTLED_TICKS:
                return success(f"at the goal ({above * 1e3:+.2f} mm)")
        else:
            self._within = 0
        self._left -= 1
        if self._left < 0:
            return failure(
                f"still {above * 1e3:.1f} mm above the goal after {self._timeout:g} s "
                f"(F_z {state.wrench[2]:.1f} N): jammed or misaligned"
            )
        floor = self._goal.p[2] - 0.002
        if not self.pressing and (abs(state.wrench[2]) > self._contact or self._z <= floor):
            self.pressing = True  # contact felt, or the target is already past the goal
        xy = self._goal.p[:2]
        if self.pressing:
            self.robot.command(
                press_command(Pose(np.r_[xy, self._goal.p[2]], self._goal.q), self._force)
            )
        else:
            self._z = max(self._z - self._dz, floor)
            self.robot.command(CartesianCommand(target=Pose(np.r_[xy, self._z], self._goal.q)))
        return RUNNING
