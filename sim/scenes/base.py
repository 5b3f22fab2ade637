"""The Scene contract: what a task scene adds to the cell and what it knows as ground truth.

`sim/cell.py` builds the robot, table and cameras, then calls `Scene.build(spec)` to add the
task objects and `add_clutter` (`sim/scenes/clutter.py`) to add the mat and distractors the
config asks for. `SimRobot.reset` calls `Scene.reset` after `mj_resetData`. `outcome` and
`object_pose` read simulator ground truth: for the evaluator, the oracle adapter and the
scripted data-collection routine only, never for a skill.

Conventions shared by all scenes:
- World frame = robot base frame; the table top is the plane z = 0.
- Each object is one body named after the object; its frame is the centre of its bottom face,
  z up. The pick object has a free joint named `<object>_free`.
- `goal_pose` is the pick object's frame when fully inserted/stacked; `insertion_depth` is how
  far it travels down from first engagement to there; `grasp_pose` is the TCP pose (z down,
  fingers closing along the TCP y axis) in the pick object's frame.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np
import trimesh

from sim.scene_configs import SceneConfig  # the config models live apart: no MuJoCo there
from sim.scenes.clutter import MAT_THICKNESS, distractor_names, place_distractors
from sim.scenes.parts import yaw_quat
from skills.robot import Pose


@dataclass(frozen=True)
class PlacementCheck:
    """Ground-truth result of an insertion/stacking attempt (paper: success and partial success).

    `partial` is true when the object sits on/in its goal but is not fully inserted; it is
    false when `success` is true.
    """

    success: bool
    partial: bool
    depth_residual: float  # m still to go along the insertion axis (0 = fully in)
    xy_error: float  # m, lateral distance of the object frame from the goal
    yaw_error: float  # rad, |yaw error| modulo the part's symmetry
    tilt: float  # rad, angle between object z and goal z


class Scene(ABC):
    """A task scene: objects, their randomisation, and ground-truth outcome."""

    name: ClassVar[str]
    config_type: ClassVar[type[SceneConfig]] = SceneConfig
    pick_object: ClassVar[str]  # the object the robot grasps (free joint)
    target_object: ClassVar[str]  # the object it is inserted into / stacked on

    @property
    @abstractmethod
    def yaw_symmetry(self) -> float:
        """rad: the pick object looks the same rotated by this about z (a class constant, or
        a property where it depends on the config)."""

    def __init__(self, config: SceneConfig | None = None, **overrides: object) -> None:
        base = config.model_dump() if config is not None else {}
        self.config = self.config_type.model_validate({**base, **overrides})

    @abstractmethod
    def build(self, spec: mujoco.MjSpec) -> None:
        """Add the scene's bodies, geoms, sites and free joints to `spec.worldbody`."""

    @abstractmethod
    def outcome(self, model: mujoco.MjModel, data: mujoco.MjData) -> PlacementCheck:
        """Ground-truth success / partial success of the current state."""

    @abstractmethod
    def goal_pose(self, model: mujoco.MjModel, data: mujoco.MjData) -> Pose:
        """Pose of the pick object's frame when fully inserted (world frame)."""

    @property
    @abstractmethod
    def insertion_depth(self) -> float:
        """How far (m) the pick object travels along -z from first engagement to `goal_pose`."""

    @abstractmethod
    def grasp_pose(self) -> Pose:
        """TCP pose in the pick object's frame for a top-down grasp."""

    @abstractmethod
    def object_mesh(self, name: str) -> trimesh.Trimesh:
        """Geometry of object `name` in its body frame (for pose estimation)."""

    @property
    def task_objects(self) -> tuple[str, ...]:
        """The scene's own object bodies: pick and target, and any others a scene adds."""
        return (self.pick_object, self.target_object)

    @property
    def objects(self) -> tuple[str, ...]:
        """Names of the scene's object bodies: its own, then the distractors."""
        return (*self.task_objects, *distractor_names(self.config.distractors))

    def goal_yaw_nearest(self, goal: Pose, yaw: float) -> float:
        """The goal yaw equivalent under the part's symmetry that is nearest to `yaw`."""
        k = np.round((yaw - goal.yaw) / self.yaw_symmetry)
        return float(goal.yaw + k * self.yaw_symmetry)

    def yaw_error(self, a: Pose, b: Pose) -> float:
        """|yaw(a) - yaw(b)| modulo the part's symmetry, in [0, symmetry / 2]."""
        d = (a.yaw - b.yaw) % self.yaw_symmetry
        return float(min(d, self.yaw_symmetry - d))

    def pick_rest_height(self) -> float:
        """z of the pick object's frame when it rests on the table (or on the mat)."""
        return MAT_THICKNESS if self.config.mat_rgba is not None else 0.0

    def reset(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        rng: np.random.Generator,
        fixture: bool,
    ) -> None:
        """Place the pick object on the table: fixed pose in fixture mode, else seeded random;
        then the distractors around it (if any)."""
        c = self.config
        if fixture:
            x, y, yaw = c.fixture_pose
        else:
            x = rng.uniform(*c.region_x)
            y = rng.uniform(*c.region_y)
            yaw = rng.uniform(*c.region_yaw)
        self.set_pick_pose(model, data, np.array([x, y, self.pick_rest_height()]), yaw)
        if c.distractors:
            place_distractors(self, model, data, rng)

    def set_pick_pose(
        self, model: mujoco.MjModel, data: mujoco.MjData, p: np.ndarray, yaw: float
    ) -> None:
        """Write the pick object's free-joint qpos (z-up, rotated by `yaw`) and zero its qvel."""
        joint = model.joint(f"{self.pick_object}_free")
        a, v = joint.qposadr[0], joint.dofadr[0]
        data.qpos[a : a + 3] = p
        data.qpos[a + 3 : a + 7] = yaw_quat(yaw)
        data.qvel[v : v + 6] = 0.0

    def object_pose(self, model: mujoco.MjModel, data: mujoco.MjData, name: str) -> Pose:
        """Ground-truth pose of object `name`'s body frame (needs mj_forward/mj_step first)."""
        body = data.body(name)
        return Pose(body.xpos.copy(), body.xquat.copy())

    def object_geom_ids(self, model: mujoco.MjModel, name: str) -> np.ndarray:
        """Geom ids of object `name` (for segmentation masks)."""
        bid = model.body(name).id
        return np.flatnonzero(model.geom_bodyid == bid)
