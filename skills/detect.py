"""Detect an object: a coarse view over its search area, then a fine view over the estimate.

Coarse: the wrist camera looks down on the search area from `coarse_height` above it; the
segmenter finds the prompted object and the pose estimator gives a first pose. Fine: the TCP
moves `fine_height` above the top of the part at that estimate (the camera then sees the part
from ~10-15 cm) and the estimate is refined with the coarse pose as prior. The result is made
canonical: of the mesh's symmetric twins, the one whose z axis points up and whose yaw is
nearest zero. FAILURE when nothing is segmented or no estimate is accepted.
"""

from __future__ import annotations

from enum import Enum

import numpy as np
import trimesh

from skills.motion import CartesianMove
from skills.perception.mesh_model import mesh_symmetries
from skills.perception.types import Mask, PoseEstimate, PoseEstimator, Segmenter
from skills.robot import Pose, Robot
from skills.skill import RUNNING, Result, Skill, failure, success

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # TCP z pointing down, x along base x


class Phase(Enum):
    COARSE_MOVE = 1
    FINE_MOVE = 2


def view_pose(point: np.ndarray, height: float) -> Pose:
    """TCP pointing down, `height` above `point`: the wrist camera looks at the point."""
    return Pose(np.asarray(point, float) + np.array([0.0, 0.0, height]), DOWN)


def canonical(pose: Pose, symmetries: list[np.ndarray]) -> Pose:
    """The symmetric twin with z up (most nearly) and yaw nearest zero."""
    twins = [Pose.from_matrix(pose.matrix() @ S) for S in symmetries]
    up = max(t.rotation[2, 2] for t in twins)
    upright = [t for t in twins if t.rotation[2, 2] > up - 1e-3]
    return min(upright, key=lambda t: abs(t.yaw))


class Detect(Skill):
    def __init__(
        self,
        robot: Robot,
        mover: CartesianMove,
        segmenter: Segmenter,
        estimator: PoseEstimator,
        camera: str = "wrist",
    ) -> None:
        super().__init__(robot)
        self.mover = mover
        self.segmenter = segmenter
        self.estimator = estimator
        self.camera = camera
        self.estimate: PoseEstimate | None = None
        self.pose: Pose | None = None

    def start(
        self,
        prompt: str,
        mesh: trimesh.Trimesh,
        centre: np.ndarray,
        coarse_height: float = 0.15,
        fine_height: float = 0.07,
        min_score: float = 0.5,
        speed: float = 0.15,
    ) -> None:
        self._prompt = prompt
        self._mesh = mesh
        self._symmetries = mesh_symmetries(mesh)
        self._top = float(mesh.bounds[1][2])  # top of the part above its frame, m
        self._fine_height = fine_height
        self._min_score = min_score
        self._speed = speed
        self.estimate = None
        self.pose = None
        self._coarse: PoseEstimate | None = None
        self._phase = Phase.COARSE_MOVE
        self.mover.start(view_pose(centre, coarse_height), speed=speed)

    def _look(self, prior: Pose | None, strict: bool) -> tuple[PoseEstimate | None, str]:
        """Capture, segment, estimate; with `strict`, reject estimates that are not accepted."""
        frame = self.robot.capture(self.camera)
        masks: list[Mask] = self.segmenter.segment(frame.rgb, self._prompt)
        if not masks:
            return None, f"no '{self._prompt}' in the {self.camera} image"
        est = self.estimator.estimate(frame, masks[0], self._mesh, prior)
        if est.score <= 0.0 or (strict and (not est.accepted or est.score < self._min_score)):
            why = est.reason or f"score {est.score:.2f} < {self._min_score:.2f}"
            return None, f"'{self._prompt}' found but its pose was rejected: {why}"
        return est, ""

    def tick(self) -> Result:
        moved = self.mover.tick()
        if not moved.done:
            return RUNNING
        if moved.status.value == "failure":
            return failure(f"cannot reach the view pose: {moved.reason}")
        if self._phase is Phase.COARSE_MOVE:
            # From afar the outline is a few pixels wide: the coarse pose only has to place
            # the fine view, and is a prior only when it passed the silhouette check.
            est, why = self._look(None, strict=False)
            if est is None:
                return failure(f"coarse view: {why}")
            self._coarse = est
            # Look down on the part's top face, whatever its height.
            centre = canonical(est.pose, self._symmetries).apply(np.array([0.0, 0.0, self._top]))
            self._phase = Phase.FINE_MOVE
            self.mover.start(view_pose(centre, self._fine_height), speed=self._speed)
            return RUNNING
        assert self._coarse is not None
        prior = self._coarse.pose if self._coarse.accepted else None
        est, why = self._look(prior, strict=True)
        if est is None:
            return failure(f"fine view: {why}")
        self.estimate = est
        self.pose = canonical(est.pose, self._symmetries)
        where = np.round(self.pose.p * 1e3, 1).tolist()
        return success(f"'{self._prompt}' at {where} mm, score {est.score:.2f}")
