"""The base of robot leaves: run one skill, map its result to a status, share run resources.

A robot leaf builds its skill on first use from the run context (robot, typed task spec, the
IK checker and the perception pair, each built once per run and kept in the context's
fields), starts it in `initialise`, ticks it in `update` and halts it in `halt`
(the robot holds its pose). Object poses and grasp offsets live on the blackboard:
`/objects/<name>/pose`, `/objects/<name>/score`, `/grasp/<name>/offset`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Generic

import numpy as np
from py_trees.common import Status
from typing_extensions import TypeVar

from behaviours.leaf import C, Leaf
from behaviours.ports import Input
from skills.robot import Pose, Robot
from skills.skill import Result, Skill
from skills.skill import Status as SkillStatus
from skills.task_spec import TaskSpec, Waypoint

if TYPE_CHECKING:  # mink loads in 0.4 s: `crux validate` never needs it
    from skills.reach import ReachabilityChecker


def pose_key(name: str) -> str:
    return f"/objects/{name}/pose"


def score_key(name: str) -> str:
    return f"/objects/{name}/score"


def offset_key(name: str) -> str:
    return f"/grasp/{name}/offset"


S = TypeVar("S", bound=Skill, default=Skill)
# The inputs of a move of the held object relative to a target (transport, the inserts).
HELD_GOAL = (
    Input("target_pose", pose_key("{target}"), "the target's estimated pose"),
    Input("grasp_offset", offset_key("{held}"), "the held object's grasp offset"),
)


class SkillLeaf(Leaf[C], Generic[C, S]):
    """A leaf driving one skill of type `S` (see module docstring); leaves that only read the
    robot or the spec leave `S` out."""

    _skill: S | None = None

    @property
    def skill(self) -> S:
        """The skill `initialise` built; reading it earlier is a bug in the leaf."""
        if self._skill is None:
            raise RuntimeError(f"{self.path}: its skill is read before `initialise` built it")
        return self._skill

    @property
    def robot(self) -> Robot:
        if self.context.robot is None:
            raise RuntimeError(f"{self.path}: this leaf needs a robot (run with a task `scene`)")
        return self.context.robot

    @property
    def spec(self) -> TaskSpec:
        if self.context.spec is None:
            self.context.spec = TaskSpec.model_validate(self.context.task)
        return self.context.spec

    @property
    def checker(self) -> ReachabilityChecker:
        if self.context.ik is None:
            from skills.reach import ReachabilityChecker

            robot = self.spec.robot
            self.context.ik = ReachabilityChecker(robot.description, robot.tcp_site)
        return self.context.ik

    def object_pose(self, name: str) -> Pose | None:
        try:
            return self.read(pose_key(name))
        except KeyError:
            return None

    def to_status(self, result: Result) -> Status:
        if result.status is SkillStatus.RUNNING:
            return Status.RUNNING
        self.feedback_message = result.reason
        return Status.SUCCESS if result.status is SkillStatus.SUCCESS else Status.FAILURE

    def halt(self) -> None:
        if self._skill is not None:
            self._skill.halt()


class MoveLeaf(SkillLeaf[C, S]):
    """A leaf whose skill is started once from a goal computed at `initialise`; a reason
    from `begin` (no pose, not held, ...) fails the first tick."""

    def make(self) -> S:
        raise NotImplementedError

    def begin(self) -> str:
        """Start the skill; a reason instead when the goal cannot be computed."""
        raise NotImplementedError

    def initialise(self) -> None:
        if self._skill is None:
            self._skill = self.make()
        self._error = self.begin()

    def update(self) -> Status:
        if self._error:
            return self.fail(self._error)
        return self.to_status(self.skill.tick())

    def held_goal(
        self, target: str, held: str, place: Pose, frame: Pose | None = None
    ) -> Pose | str:
        """TCP goal that puts the held object at `place` (target frame), nearest twin; the
        target's pose is its blackboard estimate unless `frame` is given."""
        frame = self.object_pose(target) if frame is None else frame
        if frame is None:
            return f"'{target}' has not been detected (no {target} pose on the blackboard)"
        try:
            offset: Pose = self.read(offset_key(held))
        except KeyError:
            return f"'{held}' is not held (no grasp offset on the blackboard)"
        sym = self.spec.objects[target].yaw_symmetry_deg
        now = self.robot.state().ee_pose
        return nearest_twin(frame, sym, place, lambda obj: obj @ offset.inv(), now)


def moved_into_segment(*moves: tuple[str, str]) -> dict[str, str]:
    """`renamed_params` for a leaf that takes the critical segment whole: each old param
    (left) names its field of the segment (right) in the error an old tree gets."""
    return {
        old: f"segment.{new} (pass the block whole: segment: ${{task.critical_segment}})"
        for old, new in moves
    }


def frame_matches(object_name: str, waypoint: Waypoint, role: str) -> None:
    """Config check: a waypoint must be relative to the object the leaf names."""
    if waypoint.frame != object_name:
        raise ValueError(
            f"waypoint is relative to '{waypoint.frame}' but {role} is '{object_name}'"
        )


def yaw_turn(angle: float) -> Pose:
    return Pose.from_xyz_rpy(np.zeros(3), np.array([0.0, 0.0, angle]))


def nearest_twin(
    frame: Pose, symmetry_deg: float, place: Pose, tcp_of: Callable[[Pose], Pose], current: Pose
) -> Pose:
    """Of the object's symmetric twins (turned by k * symmetry about its z), the TCP goal
    `tcp_of(twin @ place)` whose orientation is nearest the current TCP's."""
    n = max(1, round(360.0 / symmetry_deg))
    goals = [tcp_of(frame @ yaw_turn(np.radians(symmetry_deg) * k) @ place) for k in range(n)]
    return min(goals, key=lambda g: g.distance(current)[1])
