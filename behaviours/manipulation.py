"""Motion, gripper and force leaves of the MP & PE pipeline (thin: the skills do the work).

Targets are waypoints from the task spec (`${task.waypoints.NAME}`) composed with detected
object poses from the blackboard and, for place moves, the grasp offset measured at the grasp.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from py_trees.common import Status
from pydantic import Field, model_validator

from behaviours.leaf import LeafConfig, ObjectName
from behaviours.ports import Input, Output, Port
from behaviours.registry import leaf
from behaviours.skill_leaf import (
    HELD_GOAL,
    MoveLeaf,
    SkillLeaf,
    frame_matches,
    moved_into_segment,
    nearest_twin,
    offset_key,
    pose_key,
)
from skills.contact import GuardedApproach
from skills.critical_segment import CriticalSegment
from skills.grasp import Grasp, Release
from skills.insert import PlannedInsert
from skills.motion import CartesianMove
from skills.push_down import PushDown
from skills.robot import Pose
from skills.spiral import SpiralSearch
from skills.task_spec import Waypoint


class ApproachConfig(LeafConfig):
    object: ObjectName = Field(description="detected object the waypoint is relative to")
    waypoint: Waypoint = Field(description="TCP pose in the object's frame")
    speed: float = Field(0.1, gt=0.0, le=0.5, description="m/s")
    tolerance: float = Field(0.001, gt=0.0, le=0.02, description="m at the end")

    @model_validator(mode="after")
    def _frame(self) -> ApproachConfig:
        frame_matches(self.object, self.waypoint, "the object")
        return self


@leaf("approach")
class Approach(MoveLeaf[ApproachConfig, CartesianMove]):
    """Smooth Cartesian move to a waypoint relative to a detected object (IK-checked)."""

    Config = ApproachConfig
    ports: ClassVar[tuple[Port, ...]] = (
        Input("pose", pose_key("{object}"), "the object's estimated pose"),
    )

    def make(self) -> CartesianMove:
        return CartesianMove(self.robot, self.checker)

    def place(self) -> Pose | str:
        """The TCP goal in the object's frame (a reason instead when it cannot be had)."""
        return self.config.waypoint.pose

    def begin(self) -> str:
        c = self.config
        frame = self.object_pose(c.object)
        if frame is None:
            return f"'{c.object}' has not been detected (no pose on the blackboard)"
        place = self.place()
        if isinstance(place, str):
            return place
        sym = self.spec.objects[c.object].yaw_symmetry_deg
        now = self.robot.state().ee_pose
        goal = nearest_twin(frame, sym, place, lambda t: t, now)
        self.skill.start(goal, speed=c.speed, tolerance=c.tolerance)
        return ""


class TransportConfig(LeafConfig):
    target: ObjectName = Field(description="object the waypoint is relative to")
    held: ObjectName = Field(description="the grasped object")
    waypoint: Waypoint = Field(description="held object's pose in the target's frame")
    speed: float = Field(0.1, gt=0.0, le=0.5)
    tolerance: float = Field(0.002, gt=0.0, le=0.02, description="m; a heavy part sags ~1 mm")

    @model_validator(mode="after")
    def _frame(self) -> TransportConfig:
        frame_matches(self.target, self.waypoint, "the target")
        return self


@leaf("transport")
class Transport(MoveLeaf[TransportConfig, CartesianMove]):
    """Carry the held object to a waypoint relative to the target (grasp offset applied)."""

    Config = TransportConfig
    ports = HELD_GOAL

    def make(self) -> CartesianMove:
        return CartesianMove(self.robot, self.checker)

    def begin(self) -> str:
        c = self.config
        goal = self.held_goal(c.target, c.held, c.waypoint.pose)
        if isinstance(goal, str):
            return goal
        self.skill.start(goal, speed=c.speed, tolerance=c.tolerance)
        return ""


class RetreatConfig(LeafConfig):
    height: float = Field(0.08, gt=0.0, le=0.4, description="m straight up")
    speed: float = Field(0.1, gt=0.0, le=0.5)


@leaf("retreat")
class Retreat(MoveLeaf[RetreatConfig, CartesianMove]):
    """Move the TCP straight up by `height` (IK-checked)."""

    Config = RetreatConfig

    def make(self) -> CartesianMove:
        return CartesianMove(self.robot, self.checker)

    def begin(self) -> str:
        now = self.robot.state().ee_pose
        goal = Pose(now.p + np.array([0.0, 0.0, self.config.height]), now.q)
        self.skill.start(goal, speed=self.config.speed, tolerance=0.002)
        return ""


class GraspConfig(LeafConfig):
    object: ObjectName = Field(description="the object between the fingers")
    force: float = Field(40.0, gt=0.0, le=70.0, description="N squeeze")
    min_width: float = Field(0.003, ge=0.0, le=0.08, description="narrower is 'closed on nothing'")


@leaf("grasp")
class GraspLeaf(MoveLeaf[GraspConfig, Grasp]):
    """Close with a force; FAILURE when the fingers close on nothing. Writes the grasp offset."""

    Config = GraspConfig
    ports = (
        Input("pose", pose_key("{object}"), "the object's estimated pose"),
        Output("grasp_offset", offset_key("{object}"), "the object's pose in the TCP frame"),
    )

    def make(self) -> Grasp:
        return Grasp(self.robot)

    def begin(self) -> str:
        c = self.config
        self.skill.start(c.force, c.min_width)
        return ""

    def update(self) -> Status:
        status = super().update()
        if status == Status.SUCCESS:
            obj = self.object_pose(self.config.object)
            if obj is None:
                return self.fail(f"'{self.config.object}' was never detected: grasp offset unknown")
            # The offset actually obtained: where the TCP is now relative to the part.
            self.write(offset_key(self.config.object), self.robot.state().ee_pose.inv() @ obj)
        return status


class ReleaseConfig(LeafConfig):
    width: float = Field(0.07, gt=0.0, le=0.08, description="m between the pads")
    force: float = Field(40.0, gt=0.0, le=70.0)


@leaf("release")
class ReleaseLeaf(MoveLeaf[ReleaseConfig, Release]):
    """Open the fingers to `width`; FAILURE when they cannot open."""

    Config = ReleaseConfig

    def make(self) -> Release:
        return Release(self.robot)

    def begin(self) -> str:
        self.skill.start(self.config.width, self.config.force)
        return ""


class GuardedConfig(LeafConfig):
    direction: tuple[float, float, float] = Field((0.0, 0.0, -1.0), description="base frame")
    speed: float = Field(0.02, gt=0.0, le=0.1, description="m/s")
    force_threshold: float = Field(3.0, gt=0.0, le=100.0, description="N: contact")
    max_travel: float = Field(0.03, gt=0.0, le=1.0, description="m before giving up")

    @model_validator(mode="after")
    def _direction(self) -> GuardedConfig:
        if np.linalg.norm(self.direction) < 1e-6:
            raise ValueError("direction must not be zero")
        return self


CONTACT_KEY = "/contact/tcp"  # the TCP pose where the last guarded approach felt contact


@leaf("approach_until_contact")
class ApproachUntilContact(MoveLeaf[GuardedConfig, GuardedApproach]):
    """Guarded move: SUCCESS at |F| >= threshold (the TCP pose there goes to `/contact/tcp`,
    for `seated`), FAILURE when the travel is exhausted."""

    Config = GuardedConfig
    ports = (Output("contact", CONTACT_KEY, "the TCP pose at contact"),)

    def make(self) -> GuardedApproach:
        return GuardedApproach(self.robot)

    def begin(self) -> str:
        c = self.config
        self.skill.start(np.array(c.direction), c.speed, c.force_threshold, c.max_travel)
        return ""

    def update(self) -> Status:
        status = super().update()
        if status == Status.SUCCESS:
            self.write(CONTACT_KEY, self.robot.state().ee_pose)
        return status


class SeatedConfig(LeafConfig):
    travel: float = Field(gt=0.0, le=0.05, description="m below the contact pose that is seated")


@leaf("seated")
class Seated(SkillLeaf[SeatedConfig]):
    """Check: SUCCESS when the TCP is at least `travel` below where the last
    `approach_until_contact` touched (a part that clicks has gone down onto its studs), else
    FAILURE with how far it went. Robot sensing only: a part left on the stud tops after a
    premature success reads ~0.7 mm of travel for 1.7 mm studs. FAILURE without a contact."""

    Config = SeatedConfig
    ports = (Input("contact", CONTACT_KEY, "the TCP pose at the last contact"),)

    def update(self) -> Status:
        try:
            contact: Pose = self.read(CONTACT_KEY)
        except KeyError:
            return self.fail("no contact recorded (approach_until_contact first)")
        travel = float(contact.p[2] - self.robot.state().ee_pose.p[2])
        self.feedback_message = f"{travel * 1e3:.2f} mm below the contact"
        if travel < self.config.travel:
            return self.fail(
                f"not seated: {self.feedback_message} (< {self.config.travel * 1e3:.2f})"
            )
        return Status.SUCCESS


class InsertConfig(LeafConfig):
    target: ObjectName
    held: ObjectName
    waypoint: Waypoint = Field(description="held object's pose in the target frame when inserted")
    segment: CriticalSegment = Field(
        description='the task\'s critical segment, whole: "${task.critical_segment}"'
    )
    timeout: float = Field(4.0, gt=0.0, le=60.0, description="s")
    renamed_params: ClassVar[dict[str, str]] = moved_into_segment(
        ("force", "insert_force"),
        ("speed", "velocity"),
        ("contact_force", "force_threshold"),
        ("epsilon", "success_epsilon"),
        ("seat_travel", "seat_travel"),
    )

    @model_validator(mode="after")
    def _frame(self) -> InsertConfig:
        frame_matches(self.target, self.waypoint, "the target")
        return self


@leaf("planned_insert")
class PlannedInsertLeaf(MoveLeaf[InsertConfig, PlannedInsert]):
    """The baseline insert: to the goal from the pose estimates, under hybrid force control."""

    Config = InsertConfig
    ports = HELD_GOAL

    def make(self) -> PlannedInsert:
        return PlannedInsert(self.robot)

    def begin(self) -> str:
        c = self.config
        goal = self.held_goal(c.target, c.held, c.waypoint.pose)
        if isinstance(goal, str):
            return goal
        self.skill.start(goal, c.segment, c.timeout)
        return ""


class SpiralConfig(LeafConfig):
    target: ObjectName
    held: ObjectName
    waypoint: Waypoint = Field(description="held object's pose in the target frame when inserted")
    force: float = Field(8.0, gt=0.0, le=70.0, description="N pressed along -z while searching")
    pitch: float = Field(0.0005, gt=0.0, le=0.01, description="m between spiral turns")
    max_radius: float = Field(0.003, gt=0.0, le=0.02, description="m")
    speed: float = Field(0.005, gt=0.0, le=0.05, description="m/s along the spiral")
    epsilon: float = Field(0.001, gt=0.0, le=0.01, description="m above the goal: found")
    seat_travel: float | None = Field(
        None, gt=0.0, le=0.05, description="m dropped since the start: found (clicks)"
    )
    centre: Literal["goal", "here"] = Field(
        "goal",
        description="spiral around the planned goal, or around the TCP's xy and orientation "
        "now (after a learned insert, which may have moved and turned the part away from it)",
    )
    yaw_offsets: list[float] | None = Field(
        None,
        min_length=1,
        description="deg about the goal's yaw: one spiral at each in turn, the part turned "
        "there at yaw_rate first (a tight square peg enters within ~0.6 deg of the hole's yaw); "
        "absent: one spiral at the centre's orientation",
    )
    yaw_rate: float = Field(6.0, gt=0.0, le=60.0, description="deg/s between yaw offsets")
    xy_stiffness: float | None = Field(
        None, gt=0.0, le=5000.0,
        description="N/m in x, y while searching; default the controller's (600): a spiral "
        "offset must beat the press's friction to move the part at all",
    )  # fmt: skip

    @model_validator(mode="after")
    def _frame(self) -> SpiralConfig:
        frame_matches(self.target, self.waypoint, "the target")
        return self


@leaf("spiral_search")
class SpiralSearchLeaf(MoveLeaf[SpiralConfig, SpiralSearch]):
    """Classic fallback: press and spiral around the planned goal until the part drops in.

    On SUCCESS it writes the TCP pose it started pressing from to `/contact/tcp`, the pose
    its own seat travel counts from, so a later `seated` measures from there; before, a
    spiral that seated the part after an insert that never touched left `seated` with no
    contact, and the settle fallback spiralled on a seated part."""

    Config = SpiralConfig
    ports = (
        *HELD_GOAL,
        Output("contact", CONTACT_KEY, "the TCP pose it pressed from, written on SUCCESS"),
    )
    _pressed_from: Pose  # set in `begin`

    def make(self) -> SpiralSearch:
        return SpiralSearch(self.robot)

    def update(self) -> Status:
        status = super().update()
        if status is Status.SUCCESS:
            self.write(CONTACT_KEY, self._pressed_from)
        return status

    def begin(self) -> str:
        c = self.config
        goal = self.held_goal(c.target, c.held, c.waypoint.pose)
        if isinstance(goal, str):
            return goal
        now = self._pressed_from = self.robot.state().ee_pose
        if c.centre == "here":  # jumping back to the goal's yaw turned a jammed peg > 3 rad/s
            goal = Pose(np.r_[now.p[:2], goal.p[2]], goal.q if c.yaw_offsets else now.q)
        self.skill.start(
            goal, c.force, c.pitch, c.max_radius, c.speed, c.epsilon, c.seat_travel,
            start_q=now.q if c.yaw_offsets else None,
            yaw_offsets=np.radians(c.yaw_offsets or [0.0]).tolist(),
            yaw_rate=float(np.radians(c.yaw_rate)), xy_stiffness=c.xy_stiffness,
        )  # fmt: skip
        return ""


class PushDownConfig(LeafConfig):
    force: float = Field(gt=0.0, le=70.0, description="N: the demonstration's press force")
    duration: float = Field(1.0, gt=0.0, le=10.0, description="s at the force")
    timeout: float = Field(3.0, gt=0.0, le=30.0, description="s to reach it")
    speed: float | None = Field(
        None, gt=0.0, le=0.5, description="m/s the part sinks at most (None: the controller's)"
    )


@leaf("push_down")
class PushDownLeaf(MoveLeaf[PushDownConfig, PushDown]):
    """Press along -z with the demonstration's force for `duration`; FAILURE if it never builds."""

    Config = PushDownConfig

    def make(self) -> PushDown:
        return PushDown(self.robot)

    def begin(self) -> str:
        c = self.config
        self.skill.start(c.force, c.duration, c.timeout, speed=c.speed)
        return ""


class ContactGuardConfig(LeafConfig):
    max_force: float = Field(gt=0.0, le=500.0, description="N: |F| above this halts the child")


@leaf("contact_guard")
class ContactGuard(SkillLeaf[ContactGuardConfig]):
    """Guard condition: SUCCESS while |F| <= max_force; use as `guard: {condition: ...}`."""

    Config = ContactGuardConfig

    def update(self) -> Status:
        force = float(np.linalg.norm(self.robot.state().wrench[:3]))
        if force > self.config.max_force:
            return self.fail(f"contact force {force:.1f} N > {self.config.max_force:.1f} N")
        return Status.SUCCESS
