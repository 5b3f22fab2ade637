"""Spiral search: the classic fallback after a failed insert.

Pressing along -z in force mode, the x-y target follows an Archimedean spiral r = pitch *
theta / 2 pi around the start at a constant path speed; when the part finds the opening it
drops (`xy_stiffness` must let the spiral's offsets beat the friction of the press: at the
controller's 600 N/m, a 3 N press on aluminium (~1.5 N of friction) holds the part still
against offsets up to ~2.5 mm), and the
search succeeds when `SeatCheck` says seated: stalled under the press force,
part still held, and `seat_travel` below where the search started (parts that click) or,
without `seat_travel`, within `epsilon` of the goal height. FAILURE when the spiral passes
`max_radius` first.

With `yaw_offsets` the search is a sequence of spirals, each with the part turned by one
offset about the goal's yaw (the part turns to the next at `yaw_rate`, pressing at the
centre): a square peg with 0.1 mm clearance enters only within ~0.6 deg of the hole's yaw,
finer than a crop of the hole's rim resolves it, and a pressed peg feels no torque that says
which way to turn. Once the part has dropped `SINK` into an opening the search stops moving
and turning it (it would jam the part against the walls) and presses it home, with
`SINK_FORCE` while it is slow, following it in x, y, compliant in rotation; FAILURE when it
stops going deeper (`SINK_STALL`) or the last spiral passes `max_radius`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from skills.insert import STALL_SPEED, SeatCheck, press_command
from skills.robot import Pose, Robot, RobotState
from skills.skill import RUNNING, Result, Skill, failure, success

SINK = 0.001  # m below the search's start: the part found an opening (yaw_offsets searches)
SINK_FORCE = 8.0  # N pressed while the part slides home slower than STALL_SPEED: at the search's
# 2 N the walls' friction held pegs to ~0.1 mm/s; 8 N throughout let them hit bottom at > 100 N
SINK_STALL = 2.0  # s without going SINK_PROGRESS deeper: the part stopped short
SINK_PROGRESS = 0.0005  # m
SINK_ROTATION_STIFFNESS = 3.0  # Nm/rad about x, y and z while sliding home (the controller's: 30):
# held stiff in yaw, a peg that dropped in 0.6 deg off the hole's wedged 7 mm down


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
        start_q: np.ndarray | None = None,
        yaw_offsets: Sequence[float] = (0.0,),
        yaw_rate: float = 0.1,
        xy_stiffness: float | None = None,
    ) -> None:
        """Spiral about `goal`'s xy; `start_q` (default `goal.q`) is where the part turns from,
        `yaw_offsets` (rad about `goal`'s yaw) the orientations searched in turn."""
        state = self.robot.state()
        self._centre = np.r_[goal.p[:2], goal.p[2]]
        turned = (Pose.from_xyz_rpy(np.zeros(3), (0.0, 0.0, a)) @ goal for a in yaw_offsets)
        self._goals_q = [t.q for t in turned]  # world-z turns of the goal's orientation
        self._yaw_search = len(self._goals_q) > 1
        self._q = goal.q if start_q is None else np.asarray(start_q)
        self._dyaw = yaw_rate * self.robot.period
        self._goal_z = goal.p[2]
        self._force, self._xy_stiffness = force, xy_stiffness
        self._pitch, self._max_radius = pitch, max_radius
        self._ds = speed * self.robot.period
        self._theta = 0.0
        self.radius = 0.0
        self._searched = 1
        self._start_z = float(state.ee_pose.p[2])
        self._sinking = False  # the part found an opening
        self._deepest = self._start_z  # TCP z the sinking part last made progress at
        self._stalled_ticks = 0
        # Already pressing on the part below: travel counts from here.
        self._seat = SeatCheck(
            goal.p[2], epsilon, force, 0.0, seat_travel, contact_z=float(state.ee_pose.p[2])
        )

    def tick(self) -> Result:
        state = self.robot.state()
        above = float(state.ee_pose.p[2] - self._goal_z)
        if self._seat.update(state):
            return success(f"found the opening {self.radius * 1e3:.1f} mm from the start")
        if self._yaw_search:
            self._sinking = self._sinking or self._start_z - state.ee_pose.p[2] > SINK
            if self._sinking:
                return self._sink(state, above)
        if self.radius > self._max_radius:
            if len(self._goals_q) <= 1:
                turns = f" at {self._searched} orientations" if self._searched > 1 else ""
                return failure(
                    f"no opening within {self._max_radius * 1e3:.1f} mm{turns} "
                    f"(still {above * 1e3:.1f} mm above the goal)"
                )
            self._goals_q.pop(0)  # next orientation: back to the centre, then turn
            self._searched += 1
            self._theta, self.radius = 0.0, 0.0
        if not np.allclose(self._q, self._goals_q[0]):
            self._q = _turn_towards(self._q, self._goals_q[0], self._dyaw)
            self.robot.command(
                press_command(Pose(self._centre, self._q), self._force, self._xy_stiffness)
            )
            return RUNNING
        k = self._pitch / (2 * np.pi)
        self._theta += self._ds / max(k * self._theta, k * np.pi)
        self.radius = k * self._theta
        offset = self.radius * np.array([np.cos(self._theta), np.sin(self._theta), 0.0])
        self.robot.command(
            press_command(Pose(self._centre + offset, self._q), self._force, self._xy_stiffness)
        )
        return RUNNING

    def _sink(self, state: RobotState, above: float) -> Result:
        """Press the part home, harder while it is slow, following it in x, y (the walls guide
        it, not the xy where it dropped in), compliant in tilt and yaw."""
        tcp = state.ee_pose
        if tcp.p[2] < self._deepest - SINK_PROGRESS:
            self._deepest, self._stalled_ticks = float(tcp.p[2]), 0
        self._stalled_ticks += 1
        if self._stalled_ticks * self.robot.period > SINK_STALL:
            return failure(
                f"the part found an opening but stopped {above * 1e3:.1f} mm above the goal"
            )
        force = SINK_FORCE if abs(state.ee_twist[2]) < STALL_SPEED else self._force
        follow = Pose(np.r_[tcp.p[:2], self._goal_z], self._q)
        self.robot.command(
            press_command(
                follow,
                force,
                tilt_stiffness=SINK_ROTATION_STIFFNESS,
                yaw_stiffness=SINK_ROTATION_STIFFNESS,
            )
        )
        return RUNNING


def _turn_towards(q: np.ndarray, goal: np.ndarray, max_angle: float) -> np.ndarray:
    """`q` turned towards `goal` by at most `max_angle` (rad); `goal` once within it."""
    here, there = Pose(np.zeros(3), q), Pose(np.zeros(3), goal)
    angle = float(np.linalg.norm(here.rotation_error(there)))
    return goal if angle <= max_angle else here.interpolate(there, max_angle / angle).q
