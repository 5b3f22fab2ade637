"""The `oracle` adapter: simulator ground truth plus a stated noise model.

This is the ONLY perception adapter allowed to read ground truth (skills never read it; this
adapter, named in the task spec, is the one door). Benchmarks use it to fix the pose
uncertainty a pipeline runs under, so every estimate it returns says, in
`PoseEstimate.reason`, which noise it was drawn from.

- `segment(rgb, prompt)`: the object's visible pixels from MuJoCo's segmentation render of
  the camera that took `rgb` (the camera whose colour render at that size matches it). The
  prompt names the object through the `objects` mapping.
- `estimate(frame, mask, mesh, prior)`: the true pose of `objects[mask.label]` with one noise
  draw applied: translation in the base frame, rotation as a rotation vector in the base frame
  about the object's origin. Gaussian: each axis ~ N(bias, trans_mm) (rotation: rot_deg);
  uniform: each axis ~ U(bias - trans_mm, bias + trans_mm). Draws come from one generator
  seeded at construction, so the same seed and call order give the same poses.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Literal

import mujoco
import numpy as np
import trimesh
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, field_validator

from skills.perception.types import Mask, PoseEstimate
from skills.robot import Pose, RGBDFrame

if TYPE_CHECKING:
    from sim.sim_robot import GroundTruth


def _axes(value: float | Sequence[float]) -> tuple[float, float, float]:
    """A number means the same value on x, y and z."""
    if isinstance(value, int | float):
        return (float(value),) * 3
    out = tuple(float(v) for v in value)
    if len(out) != 3:
        raise ValueError(f"a bias needs 1 or 3 values, got {len(out)}")
    return out


class OracleNoise(BaseModel):
    """Pose noise of the oracle: spread (mm, degrees) per axis and a constant bias."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    distribution: Literal["uniform", "gaussian"] = "gaussian"
    trans_mm: float = 0.0  # Gaussian sigma or uniform half-width, per axis
    rot_deg: float = 0.0
    # "planar": the spread and the bias move x, y and turn about z only (a part resting on a
    # table is mislocated in the plane, not lifted or tilted: the paper's pose uncertainty)
    axes: Literal["all", "planar"] = "all"
    bias_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)  # base frame
    bias_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)  # rotation vector, base frame

    @field_validator("bias_mm", "bias_deg", mode="before")
    @classmethod
    def _broadcast(cls, value: Any) -> tuple[float, float, float]:
        return _axes(value)

    @field_validator("trans_mm", "rot_deg")
    @classmethod
    def _non_negative(cls, value: float) -> float:
        if value < 0:
            raise ValueError(f"a spread must be >= 0, got {value}")
        return value

    @staticmethod
    def of(noise: OracleNoise | BaseModel | Mapping[str, Any] | None) -> OracleNoise:
        """Accept this model, any pydantic model or mapping with the same fields, or None."""
        if noise is None:
            return OracleNoise()
        if isinstance(noise, OracleNoise):
            return noise
        if isinstance(noise, BaseModel):
            noise = noise.model_dump()
        return OracleNoise.model_validate(dict(noise))

    def describe(self) -> str:
        bias = f"bias {list(self.bias_mm)} mm / {list(self.bias_deg)} deg"
        spread = f"{self.distribution} {self.trans_mm} mm / {self.rot_deg} deg"
        planar = " (x, y, yaw only)" if self.axes == "planar" else ""
        return f"oracle: {spread}{planar}, {bias}"


class OracleAdapter:
    """Segmenter and PoseEstimator from ground truth (see module docstring)."""

    def __init__(
        self,
        ground_truth: GroundTruth,
        noise: OracleNoise | BaseModel | Mapping[str, Any] | None,
        seed: int | None,
        objects: Mapping[str, str] | Sequence[str],
    ) -> None:
        self.ground_truth = ground_truth
        self.noise = OracleNoise.of(noise)
        self._rng = np.random.default_rng(seed)
        self.objects: dict[str, str] = (
            dict(objects) if isinstance(objects, Mapping) else {name: name for name in objects}
        )
        model = ground_truth.model
        for body in self.objects.values():
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body) < 0:
                raise KeyError(f"oracle: no body {body!r} in the simulated cell")
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        self._last_camera: str | None = None

    def describe(self) -> str:
        return self.noise.describe()

    # ---- Segmenter -------------------------------------------------------------------------
    def segment(self, rgb: NDArray[np.uint8], prompt: str) -> list[Mask]:
        body = self._body(prompt)
        camera = self._camera_for(rgb)
        seg = self._render(camera, rgb.shape[0], rgb.shape[1], segmentation=True)
        geoms = np.flatnonzero(
            self.ground_truth.model.geom_bodyid == self.ground_truth.model.body(body).id
        )
        mask = (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & np.isin(seg[..., 0], geoms)
        if not mask.any():
            return []
        return [Mask.from_bool(mask, 1.0, prompt)]

    # ---- PoseEstimator ---------------------------------------------------------------------
    def estimate(
        self,
        frame: RGBDFrame,
        mask: Mask,
        mesh: trimesh.Trimesh,
        prior: Pose | None = None,
    ) -> PoseEstimate:
        truth = self.ground_truth.object_pose(self._body(mask.label))
        return PoseEstimate(
            pose=self.perturb(truth),
            score=1.0,
            iou=1.0,
            residual=0.0,
            elapsed=0.0,
            accepted=True,
            reason=self.describe(),
        )

    def perturb(self, truth: Pose) -> Pose:
        """`truth` with one draw of the noise model (the estimate's error is this draw)."""
        n = self.noise
        planar = n.axes == "planar"
        xy, z = np.array([1.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
        dp = self._draw(n.trans_mm, n.bias_mm, xy if planar else np.ones(3)) * 1e-3
        dr = np.radians(self._draw(n.rot_deg, n.bias_deg, z if planar else np.ones(3)))
        dq = np.empty(4)
        mujoco.mju_axisAngle2Quat(dq, dr / max(np.linalg.norm(dr), 1e-300), np.linalg.norm(dr))
        rotated = Pose(np.zeros(3), dq) @ Pose(np.zeros(3), truth.q)
        return Pose(truth.p + dp, rotated.q)

    def _draw(
        self, spread: float, bias: tuple[float, float, float], axes: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """bias + one draw of the spread, both on the `axes` only (1.0: on, 0.0: exact)."""
        if self.noise.distribution == "gaussian":
            return axes * (np.asarray(bias) + self._rng.normal(0.0, spread, 3))
        return axes * (np.asarray(bias) + self._rng.uniform(-spread, spread, 3))

    # ---- internals -------------------------------------------------------------------------
    def _body(self, prompt: str) -> str:
        try:
            return self.objects[prompt]
        except KeyError:
            raise KeyError(
                f"oracle: no object for prompt {prompt!r}; known: {sorted(self.objects)}"
            ) from None

    def _camera_for(self, rgb: NDArray[np.uint8]) -> str:
        """The cell camera that took `rgb`: the one whose colour render at its size matches.
        The camera found last time is tried first and taken when its render equals `rgb`
        exactly (the cell's own renders do): one render instead of one per camera."""
        model = self.ground_truth.model
        h, w = rgb.shape[:2]
        last = self._last_camera
        if last is not None and np.array_equal(self._render(last, h, w), rgb):
            return last
        names = [model.camera(i).name for i in range(model.ncam)]
        if not names:
            raise ValueError("oracle: the simulated cell has no camera")
        gaps = [np.abs(self._render(n, h, w).astype(np.int16) - rgb).mean() for n in names]
        self._last_camera = names[int(np.argmin(gaps))]
        return self._last_camera

    def _render(self, camera: str, h: int, w: int, segmentation: bool = False) -> NDArray:
        renderer = self._renderers.get((h, w))
        if renderer is None:
            renderer = self._renderers[(h, w)] = mujoco.Renderer(self.ground_truth.model, h, w)
        if segmentation:
            renderer.enable_segmentation_rendering()
        else:
            renderer.disable_segmentation_rendering()
        renderer.update_scene(self.ground_truth.data, camera=camera)
        return renderer.render().copy()

    def close(self) -> None:
        """Free the rendering contexts."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
