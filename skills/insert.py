"""Planned insertion (the MP & PE baseline) under hybrid force-position control.

The goal TCP pose comes from the pose estimates (target object pose, demonstrated insert
waypoint, grasp offset). x, y and the rotations are impedance-controlled onto the goal; z
descends at the critical segment's `velocity` until the F/T reads contact
(|F_z| > `force_threshold`), then switches to force mode and presses with `insert_force` N along
-z (2 cm/s, 3 N, 10 N inserted a 0.1 mm-clearance peg in this simulator); it also switches once
the descending target is 2 mm past the goal (a soft contact the impedance alone would press
with less than `force_threshold`). SUCCESS once `SeatCheck` says seated (from the robot's own
kinematics and F/T, never ground truth, within `success_epsilon` or by `seat_travel`); FAILURE
when not seated after `timeout` (jammed, misaligned, on the rim).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from skills.critical_segment import CriticalSegment
from skills.robot import CartesianCommand, Pose, Robot, RobotState
from skills.skill import RUNNING, Result, Skill, failure, success

SETTLED_TICKS = 3  # ticks stalled under the press force before declaring the part seated
STALL_SPEED = 0.002  # m/s: |v_z| below this counts as stalled


@dataclass
class SeatCheck:
    """Whether the part is seated, judged from what the robot feels where it can be.

    Parts that click (`seat_travel` set, e.g. LEGO): seated once the TCP has gone down
    `seat_travel` since the first contact and stalls under the press force; this does not
    depend on the estimated goal height, so z error in the pose estimates cannot make a part
    resting on the studs look seated. Otherwise (a peg slides in without touching): seated when
    it stalls under the press force within `epsilon` of the estimated goal height. Either way
    the fingers must still hold the part.
    """

    goal_z: float
    epsilon: float
    force: float
    contact_force: float
    seat_travel: float | None = None
    contact_z: float | None = None
    stalled: int = 0

    def update(self, state: RobotState) -> str:
        """Feed one state; a success note once seated, else ''."""
        z = float(state.ee_pose.p[2])
        if self.contact_z is None and abs(state.wrench[2]) > self.contact_force:
            self.contact_z = z
        pressed = -state.wrench[2] >= 0.7 * self.force and abs(state.ee_twist[2]) < STALL_SPEED
        # A part that left the fingers (dropped, flipped) lets the TCP sink: never "seated".
        self.stalled = self.stalled + 1 if pressed and state.gripper_grasping else 0
        if self.stalled < SETTLED_TICKS:
            return ""
        if self.seat_travel is not None:
            travel = 0.0 if self.contact_z is None else self.contact_z - z
            if travel >= self.seat_travel:
                return (
                    f"seated: {travel * 1e3:.2f} mm down since contact, stalled at the press force"
                )
            return ""
        above = z - self.goal_z
        if above <= self.epsilon:
            return f"at the goal ({above * 1e3:+.2f} mm), stalled at the press force"
        return ""


def sink_damping(force: float, speed: float | None) -> np.ndarray | None:
    """Force-axis damping (z) under which a part pressed with `force` N that gives way (drops
    into its hole) sinks at most `speed` m/s; None (the controller's damping) for None."""
    return None if speed is None else np.array([0.0, 0.0, force / speed, 0.0, 0.0, 0.0])


def press_command(
    target: Pose,
    force: float,
    xy_stiffness: float | None = None,
    tilt_stiffness: float | None = None,
    sink_speed: float | None = None,
    yaw_stiffness: float | None = None,
) -> CartesianCommand:
    """Impedance on x, y and rotations towards `target`; force mode pressing `force` along -z.
    `xy_stiffness` (N/m) for moves that must overcome friction, `tilt_stiffness` (Nm/rad about
    x, y) to let walls straighten a part, `yaw_stiffness` (Nm/rad about z) to let them turn it;
    any None: the controller's default. `sink_speed` (m/s) damps the press (`sink_damping`)."""
    command = CartesianCommand(
        target=target,
        force_axes=(2,),
        wrench=np.array([0.0, 0.0, -force, 0.0, 0.0, 0.0]),
        force_damping=sink_damping(force, sink_speed),
    )
    if xy_stiffness is None and tilt_stiffness is None and yaw_stiffness is None:
        return command
    stiffness = command.stiffness.copy()
    if xy_stiffness is not None:
        stiffness[:2] = xy_stiffness
    if tilt_stiffness is not None:
        stiffness[3:5] = tilt_stiffness
    if yaw_stiffness is not None:
        stiffness[5] = yaw_stiffness
    return replace(command, stiffness=stiffness)


class PlannedInsert(Skill):
    def __init__(self, robot: Robot) -> None:
        super().__init__(robot)
        self.pressing = False

    def start(self, goal: Pose, segment: CriticalSegment, timeout: float = 4.0) -> None:
        s = segment
        self._goal = goal
        self.seat = SeatCheck(
            goal.p[2], s.success_epsilon, s.insert_force, s.force_threshold, s.seat_travel
        )
        self._force = s.insert_force
        self._dz = s.velocity * self.robot.period
        self._contact = s.force_threshold
        self._left = int(np.ceil(timeout / self.robot.period))
        self._timeout = timeout
        self._z = self.robot.state().ee_pose.p[2]
        self.pressing = False

    def tick(self) -> Result:
        state = self.robot.state()
        above = float(state.ee_pose.p[2] - self._goal.p[2])
        seated = self.seat.update(state)
        if seated:
            return success(seated)
        self._left -= 1
        if self._left < 0:
            return failure(
                f"not seated after {self._timeout:g} s ({above * 1e3:.1f} mm above the estimated "
                f"goal, F_z {state.wrench[2]:.1f} N): jammed or misaligned"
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
