"""The task spec (`tasks/<task>/task.yaml`) as a typed model: what one task needs beyond a tree.

Objects (prompt, mesh, colour, where to look for them), the simulated scene (read by the sim
runner only), the perception adapter and its noise model, waypoints relative to object frames
(derived from the recorded demonstration), the critical segment (`skills.critical_segment`)
and the push-down force, the safety envelope's limits (`skills.safety`) and the faults an
evaluation injects (plain data here: `crux.evaluation.fault_models`
validates them). Trees reference it as `${task.waypoints.preinsert}`; `crux.task.load_task`
validates files against this model with `file:line:col` errors.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Literal

import numpy as np
from pydantic import BeforeValidator, ConfigDict, Field, model_validator
from pydantic_core import PydanticCustomError

from skills.critical_segment import CriticalSegment
from skills.perception.registry import ADAPTERS, unknown_adapter
from skills.robot import Pose
from skills.safety import SafetyLimits
from skills.user_model import Quaternion, UserModel

Vec3 = tuple[float, float, float]
Quat = Quaternion


class Strict(UserModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SearchArea(Strict):
    """Where a part is expected: the coarse view looks down on `centre` (base frame, m)."""

    centre: Vec3
    radius: float = Field(0.08, gt=0.0, le=0.5, description="m; the coarse view must cover it")


class ObjectSpec(Strict):
    prompt: str = Field(min_length=1, description="what the segmenter is asked for")
    mesh: str = Field(min_length=1, description="mesh file (STL/OBJ/PLY), relative to task.yaml")
    colour: str = Field(min_length=1, description="a colour name, for people and reports")
    search: SearchArea
    yaw_symmetry_deg: float = Field(
        360.0, gt=0.0, le=360.0, description="the part looks the same turned by this about z"
    )


class SceneSpec(Strict):
    """The simulated scene (sim runner only; skills never read it)."""

    name: str = Field(min_length=1)
    config: dict[str, object] = Field(default_factory=dict)
    fixture: bool = Field(False, description="pick object at the fixture pose, not randomised")


class NoiseSpec(Strict):
    """Pose noise of the `oracle` adapter: every report states what it ran under."""

    distribution: Literal["uniform", "gaussian"] = "gaussian"
    trans_mm: float = Field(0.0, ge=0.0, le=100.0)
    rot_deg: float = Field(0.0, ge=0.0, le=180.0)
    bias_mm: float = Field(0.0, ge=0.0, le=100.0)
    bias_deg: float = Field(0.0, ge=0.0, le=180.0)
    axes: Literal["all", "planar"] = Field("all", description="planar: x, y and yaw only")


def _known_adapter(name: object) -> object:
    """An adapter of the perception registry, before the str check (which would answer a
    number with "not a string" rather than with the names)."""
    if name in ADAPTERS:
        return name
    raise PydanticCustomError("literal_error", unknown_adapter(name))


class PerceptionSpec(Strict):
    adapter: Annotated[str, BeforeValidator(_known_adapter)] = Field(
        "classical",
        json_schema_extra={"enum": list(ADAPTERS)},
        description="who segments and estimates poses (skills/perception/registry.py)",
    )
    url: str | None = Field(None, description="service adapter: base URL of the server")
    noise: NoiseSpec = Field(default_factory=NoiseSpec)
    seed: int = Field(0, ge=0, description="seeds the oracle's noise (eval sets it per trial)")

    @model_validator(mode="after")
    def _service_needs_url(self) -> PerceptionSpec:
        if self.adapter == "service" and not self.url:
            raise ValueError("the service adapter needs `url`")
        return self


class Waypoint(Strict):
    """A pose relative to an object's frame (`frame: base` for the robot base).

    For pick waypoints it is the TCP pose in the pick object's frame; for place waypoints
    (`preinsert`, `insert`) the held object's pose in the target object's frame.
    """

    frame: str = Field(min_length=1)
    p: Vec3
    q: Quat = (1.0, 0.0, 0.0, 0.0)

    @property
    def pose(self) -> Pose:
        return Pose(np.array(self.p), np.array(self.q))


class Spiral(Strict):
    """The spiral-search fallback: press lightly and spiral until the part drops in."""

    force: float = Field(gt=0.0, le=70.0, description="N along -z: low, or friction drags")
    pitch: float = Field(gt=0.0, le=0.01, description="m between turns: <= 2x the clearance")
    max_radius: float = Field(gt=0.0, le=0.02, description="m: the pose uncertainty")
    speed: float = Field(gt=0.0, le=0.05, description="m/s along the spiral")


class PushDown(Strict):
    force: float = Field(gt=0.0, le=70.0, description="N, the demonstration's press force")
    duration: float = Field(1.0, gt=0.0, le=10.0, description="s at the force")
    speed: float | None = Field(
        None, gt=0.0, le=0.5, description="m/s the part sinks at most while pressed (damped)"
    )


class Demonstration(Strict):
    """Where `crux demo record` stored the demonstration (relative to task.yaml)."""

    dir: str = "demo"
    pick_object: str
    target_object: str


class RobotSpec(Strict):
    description: str = Field(description="MJCF of the arm, relative to task.yaml (IK checks)")
    tcp_site: str = "tcp"
    cameras: tuple[str, ...] = Field(
        ("wrist", "overview"), min_length=1, description="the cell's cameras: what `detect` may use"
    )


class TaskSpec(Strict):
    task: str = Field(min_length=1)
    description: str = ""
    robot: RobotSpec
    scene: SceneSpec | None = None
    objects: dict[str, ObjectSpec] = Field(min_length=1)
    perception: PerceptionSpec = Field(default_factory=PerceptionSpec)
    demonstration: Demonstration
    waypoints: dict[str, Waypoint] = Field(default_factory=dict)
    critical_segment: CriticalSegment
    spiral: Spiral
    push_down: PushDown
    safety: SafetyLimits = Field(default_factory=SafetyLimits)
    faults: Sequence[object] = Field(
        default_factory=list, description="what an evaluation injects; skills never read it"
    )

    @model_validator(mode="after")
    def _frames_exist(self) -> TaskSpec:
        names = set(self.objects)
        for role in ("pick_object", "target_object"):
            obj = getattr(self.demonstration, role)
            if obj not in names:
                raise ValueError(f"demonstration.{role} '{obj}' is not one of the objects")
        for key, wp in self.waypoints.items():
            if wp.frame != "base" and wp.frame not in names:
                raise ValueError(f"waypoint '{key}': frame '{wp.frame}' is not an object or base")
        return self
