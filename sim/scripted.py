"""Scripted ground-truth pick, transport and insert: the reference demonstration.

Drives a robot only through `skills.robot.Robot` (command, gripper, step, state) and reads
object poses from simulator ground truth. It is the one place where ground-truth motion is
allowed: it records demonstrations (`crux demo record`), brings the Gymnasium envs to the start
of the critical segment, and checks that the cell can do the task at all. Skills never use it.

Every phase is a generator that advances the robot one control period per item, so a caller
can record each step, stop at the critical segment, or run it to the end with `run`.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from sim.scenes.base import PlacementCheck, Scene
from sim.sim_robot import GroundTruth
from skills.robot import CartesianCommand, Pose, Robot

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # TCP z pointing down, x along base x


class ScriptedConfig(BaseModel):
    """Speeds, heights and forces of the scripted routine (SI units)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    approach_height: float = Field(0.08, gt=0.0, description="above grasp and goal, m")
    speed: float = Field(0.15, gt=0.0, description="free-space TCP speed, m/s")
    slow_speed: float = Field(0.03, gt=0.0, description="last centimetres, m/s")
    turn_speed: float = Field(1.0, gt=0.0, description="rad/s")
    open_width: float = Field(0.07, gt=0.0)
    grip_force: float = Field(40.0, gt=0.0)
    pre_insert_height: float = Field(
        0.004, description="object above first engagement at the segment start, m"
    )
    align_tol: float = Field(3e-5, gt=0.0, description="xy error to reach before inserting, m")
    contact_force: float = Field(3.0, gt=0.0, description="|F_z| that switches z to force mode")
    guarded_speed: float = Field(0.01, gt=0.0, description="z speed until contact, m/s")
    servo_gain: float = Field(0.5, gt=0.0, le=1.0, description="per period, object xy/yaw error")
    press_force: float | None = Field(
        None, gt=0.0, description="force-mode set-point along -z, N; None: the scene's"
    )
    insert_timeout: float = Field(4.0, gt=0.0, description="s")
    settle_time: float = Field(0.3, ge=0.0, description="s at each waypoint")


class ScriptedInsertion:
    """Pick the scene's pick object, carry it above the goal and insert it, with ground truth."""

    def __init__(
        self, robot: Robot, truth: GroundTruth, config: ScriptedConfig | None = None
    ) -> None:
        if truth.scene is None:
            raise ValueError("the scripted insertion needs a cell with a scene (its objects)")
        self.robot = robot
        self.truth = truth
        self.scene: Scene = truth.scene
        self.config = config or ScriptedConfig()
        self.target = robot.state().ee_pose  # the last commanded TCP pose

    # --- ground truth ------------------------------------------------------------------
    def _pose(self, name: str) -> Pose:
        t = self.truth
        return self.scene.object_pose(t.model, t.data, name)

    def outcome(self) -> PlacementCheck:
        t = self.truth
        return self.scene.outcome(t.model, t.data)

    def grasp_tcp(self) -> Pose:
        """TCP pose for grasping the pick object, yaw chosen nearest to the current TCP yaw."""
        scene = self.scene
        obj = self._pose(scene.pick_object)
        tcp = obj @ scene.grasp_pose()
        yaw = scene.goal_yaw_nearest(tcp, self.target.yaw)
        return Pose(tcp.p, _down(yaw))

    def insert_tcp(self, offset: np.ndarray | None = None, dyaw: float = 0.0) -> Pose:
        """TCP pose that puts the grasped object at its goal (plus a world offset and yaw)."""
        scene = self.scene
        t = self.truth
        goal = scene.goal_pose(t.model, t.data)
        held = self._pose(scene.pick_object)
        yaw = scene.goal_yaw_nearest(goal, held.yaw)
        goal = Pose.from_xyz_rpy(goal.p, (0.0, 0.0, yaw))
        # The in-hand pose now, from ground truth: the object may have moved in the fingers.
        in_hand = self.robot.state().ee_pose.inv() @ held
        tcp = goal @ in_hand.inv()
        shift = np.zeros(3) if offset is None else np.asarray(offset, float)
        turn = Pose.from_xyz_rpy(np.zeros(3), (0.0, 0.0, dyaw))
        return Pose(tcp.p + shift, (turn @ Pose(np.zeros(3), tcp.q)).q)

    # --- motion primitives -------------------------------------------------------------
    def hold(self, seconds: float) -> Iterator[None]:
        """Keep commanding the current target for `seconds`."""
        for _ in range(max(1, round(seconds / self.robot.period))):
            self.robot.command(CartesianCommand(target=self.target))
            self.robot.step()
            yield

    def move_to(self, goal: Pose, speed: float | None = None) -> Iterator[None]:
        """Straight line (and slerp) from the current target to `goal`, then settle."""
        c = self.config
        speed = speed or c.speed
        start = self.target
        dist, angle = start.distance(goal)
        duration = max(dist / speed, angle / c.turn_speed, self.robot.period)
        n = max(1, int(np.ceil(duration / self.robot.period)))
        for i in range(1, n + 1):
            s = i / n
            s = s * s * (3 - 2 * s)  # smoothstep: no velocity jump at either end
            self.target = start.interpolate(goal, s)
            self.robot.command(CartesianCommand(target=self.target))
            self.robot.step()
            yield
        yield from self.hold(c.settle_time)

    def set_gripper(self, width: float, force: float, seconds: float) -> Iterator[None]:
        """Command the fingers and hold the arm still while they move."""
        self.robot.gripper(width, force)
        yield from self.hold(seconds)

    # --- phases ------------------------------------------------------------------------
    def pick(self) -> Iterator[None]:
        """Open, approach from above, descend, grasp, lift."""
        c = self.config
        up = np.array([0.0, 0.0, c.approach_height])
        yield from self.set_gripper(c.open_width, c.grip_force, 0.3)
        grasp = self.grasp_tcp()
        yield from self.move_to(Pose(grasp.p + up, grasp.q))
        grasp = self.grasp_tcp()
        yield from self.move_to(grasp, c.slow_speed)
        yield from self.set_gripper(0.0, c.grip_force, 0.6)
        yield from self.move_to(Pose(self.target.p + up, self.target.q))

    def to_segment_start(
        self, offset: np.ndarray | None = None, dyaw: float = 0.0
    ) -> Iterator[None]:
        """Carry the grasped object above its goal: `pre_insert_height` up, plus `offset`."""
        c = self.config
        lift = np.array([0.0, 0.0, self.scene.insertion_depth + c.pre_insert_height])
        shift = lift if offset is None else lift + np.asarray(offset, float)
        above = self.insert_tcp(shift + np.array([0.0, 0.0, c.approach_height]), dyaw)
        yield from self.move_to(above)
        yield from self.move_to(self.insert_tcp(shift, dyaw), c.slow_speed)

    def _object_error(self) -> tuple[np.ndarray, float]:
        """Ground-truth (xy, yaw) error from the held object to its goal, in the base frame."""
        scene, t = self.scene, self.truth
        goal = scene.goal_pose(t.model, t.data)
        held = self._pose(scene.pick_object)
        dyaw = scene.goal_yaw_nearest(goal, held.yaw) - held.yaw
        return np.r_[goal.p[:2] - held.p[:2], 0.0], dyaw

    def _shifted_target(self, gain: float) -> Pose:
        """The target moved by `gain` times the object's error (xy and yaw)."""
        err, dyaw = self._object_error()
        turn = Pose.from_xyz_rpy(np.zeros(3), (0.0, 0.0, gain * dyaw))
        return Pose(self.target.p + gain * err, (turn @ Pose(np.zeros(3), self.target.q)).q)

    def align(self, max_iterations: int = 10) -> Iterator[None]:
        """Null the object's xy and yaw error to the goal using ground truth (closed loop)."""
        for _ in range(max_iterations):
            err, dyaw = self._object_error()
            if np.linalg.norm(err) < self.config.align_tol and abs(dyaw) < 2e-3:
                return
            yield from self.move_to(self._shifted_target(1.0))

    def insert(self) -> Iterator[None]:
        """Guarded descent until contact, then press along -z in force mode until inserted.

        Throughout, x, y and yaw servo the object onto the goal with ground truth: the arm's
        tracking error (~0.1 mm) is as large as the clearance.
        """
        c = self.config
        press = c.press_force or self.scene.config.press_force
        dz = c.guarded_speed * self.robot.period
        t_end = self.robot.state().time + c.insert_timeout
        pressing = False
        while self.robot.state().time < t_end:
            state = self.robot.state()
            if not pressing and abs(state.wrench[2]) > c.contact_force:
                pressing = True
            self.target = self._shifted_target(c.servo_gain)
            if pressing:
                cmd = CartesianCommand(
                    target=self.target,
                    force_axes=(2,),
                    wrench=np.array([0.0, 0.0, -press, 0.0, 0.0, 0.0]),
                )
            else:
                self.target = Pose(self.target.p - np.array([0.0, 0.0, dz]), self.target.q)
                cmd = CartesianCommand(target=self.target)
            self.robot.command(cmd)
            self.robot.step()
            yield
            if self.outcome().success:
                break
        self.target = Pose(self.robot.state().ee_pose.p, self.target.q)

    def release(self) -> Iterator[None]:
        """Open the fingers and back off upwards."""
        c = self.config
        yield from self.set_gripper(c.open_width, c.grip_force, 0.5)
        up = np.array([0.0, 0.0, c.approach_height])
        yield from self.move_to(Pose(self.target.p + up, self.target.q))

    def steps(self) -> Iterator[str]:
        """The whole routine, yielding the phase name after every control period.

        "align" and "insert" are the critical segment; "pick" and "transport" the free-space
        part a demonstration replays.
        """
        for name, phase in (
            ("pick", self.pick),
            ("transport", self.to_segment_start),
            ("align", self.align),
            ("insert", self.insert),
            ("release", self.release),
        ):
            for _ in phase():
                yield name

    def run(self) -> PlacementCheck:
        """Run every phase and return the ground-truth outcome."""
        for _ in self.steps():
            pass
        return self.outcome()


def _down(yaw: float) -> np.ndarray:
    """Quaternion of a TCP pointing down (z = -base z) turned by `yaw` about base z."""
    return (Pose.from_xyz_rpy(np.zeros(3), (0.0, 0.0, yaw)) @ Pose(np.zeros(3), DOWN)).q
