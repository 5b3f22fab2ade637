"""The detect leaf: find an object (coarse then fine view), put its pose on the blackboard."""

from __future__ import annotations

import numpy as np
import trimesh
from py_trees.common import Status
from pydantic import Field

from behaviours.leaf import CameraName, LeafConfig, ObjectName
from behaviours.ports import Output
from behaviours.registry import leaf
from behaviours.skill_leaf import SkillLeaf, pose_key, score_key
from skills.detect import Detect
from skills.motion import CartesianMove
from skills.perception.registry import make_perception


class DetectConfig(LeafConfig):
    object: ObjectName = Field(description="object name in the task spec")
    coarse_height: float = Field(0.15, ge=0.05, le=0.6, description="TCP above the search area, m")
    fine_height: float = Field(0.07, ge=0.03, le=0.3, description="TCP above the estimate, m")
    min_score: float = Field(0.5, ge=0.0, le=1.0, description="reject weaker estimates")
    speed: float = Field(0.15, gt=0.0, le=0.5, description="m/s between views")
    camera: CameraName = Field("wrist", description="the camera it looks through (the robot's)")


@leaf("detect")
class DetectLeaf(SkillLeaf[DetectConfig, Detect]):
    """Find an object with a coarse then a fine wrist view; FAILURE when nothing is found."""

    Config = DetectConfig
    ports = (
        Output("pose", pose_key("{object}"), "the object's estimated pose"),
        Output("score", score_key("{object}"), "the estimate's score"),
    )

    def initialise(self) -> None:
        spec = self.spec
        obj = spec.objects.get(self.config.object)
        if obj is None:
            self._error = f"no object '{self.config.object}' in the task spec"
            return
        self._error = ""
        context = self.context
        if self._skill is None:
            if context.perception is None:
                context.perception = make_perception(spec, self.robot, spec.perception.seed)
            seg, est = context.perception
            mover = CartesianMove(self.robot, self.checker)
            self._skill = Detect(self.robot, mover, seg, est, self.config.camera)
        mesh = context.meshes.get(obj.mesh)
        if mesh is None:
            mesh = context.meshes[obj.mesh] = trimesh.load_mesh(obj.mesh)
        c = self.config
        self.skill.start(
            obj.prompt,
            mesh,
            np.array(obj.search.centre),
            c.coarse_height,
            c.fine_height,
            c.min_score,
            c.speed,
        )

    def update(self) -> Status:
        if self._error:
            return self.fail(self._error)
        status = self.to_status(self.skill.tick())
        if status == Status.SUCCESS:
            assert self.skill.pose is not None and self.skill.estimate is not None
            self.write(pose_key(self.config.object), self.skill.pose)
            self.write(score_key(self.config.object), self.skill.estimate.score)
        return status
