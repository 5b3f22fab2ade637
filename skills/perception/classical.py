"""The `classical` adapter: weight-free pose estimation from one RGB-D frame, mask and mesh.

Pipeline (measured on MuJoCo renders, `bench/perception_speed.py`): back-project the masked depth;
without a prior, start ICP from every table-top resting orientation of the mesh at 24 yaws
and keep the few best; refine those with depth plus the mask outline; choose by depth
residual, rendered-silhouette IoU and whether the pose sinks into the level surface seen
around the mask; flag results below `MIN_SILHOUETTE_IOU`. With a prior (a coarse estimate)
the search starts only from the prior and its symmetric twins, and the result is the twin
nearest the prior; a prior that leads nowhere (or into the table) falls back to the full
search.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray

from skills.perception.colour_segmentation import ColourSegmenter
from skills.perception.depth_cloud import masked_points, support_height
from skills.perception.mesh_model import MeshModel, MeshModelCache
from skills.perception.registration import Mat, icp_point_to_plane, refine
from skills.perception.silhouette import OutlineTarget, iou
from skills.perception.types import MIN_SILHOUETTE_IOU, Mask, PoseEstimate
from skills.robot import Pose, RGBDFrame

YAW_STEPS = 24
COARSE_POINTS, FINE_POINTS = 150, 1000
CANDIDATES = 16  # distinct coarse results whose silhouettes are checked
KEEP = 4  # of those, how many go on to the fine stage
MIN_POINTS = 50
SINK_TOLERANCE = 0.0008  # m below the surface around the mask: depth noise at ~30 cm


def _rot_z(angle: float) -> Mat:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _subsample(points: Mat, count: int, rng: np.random.Generator) -> Mat:
    return points if len(points) <= count else points[rng.choice(len(points), count, replace=False)]


def _gaps(a: Mat, stack: Mat) -> Mat:
    """One distance from a 4x4 pose to each of a stack: mm of translation plus degrees / 3."""
    dp = np.linalg.norm(stack[:, :3, 3] - a[:3, 3], axis=1) * 1e3
    c = (np.einsum("ij,nij->n", a[:3, :3], stack[:, :3, :3]) - 1) / 2
    return dp + np.degrees(np.arccos(np.clip(c, -1, 1))) / 3


@dataclass(frozen=True)
class _Found:
    T_bo: NDArray[np.floating]
    rms: float
    iou: float
    sunk: float  # m the object's lowest point lies below the surface under it (0: none seen)
    cost: float


class _View:
    """One estimate's inputs, prepared once: the cloud's subsamples, the mask's outline, the
    surface the object stands on; `judge` scores a candidate pose against all of them."""

    def __init__(self, frame: RGBDFrame, mask: Mask, model: MeshModel, cloud: Mat) -> None:
        rng = np.random.default_rng(0)
        self.model, self.mask, self.K = model, mask.mask, frame.K
        self.data = _subsample(cloud, FINE_POINTS, rng)
        self.coarse = _subsample(self.data, COARSE_POINTS, rng)
        self.outline = OutlineTarget(mask.mask)
        self.T_cam_base = frame.camera_pose.inv().matrix()
        self.support = support_height(frame, mask.mask)

    def judge(self, T_bo: NDArray[np.floating], rms: float) -> _Found:
        """0.5 mm of RMS depth residual costs as much as 2 % of silhouette IoU, and as much as
        0.5 mm of sinking into the surface below (beyond the tolerance)."""
        sil = self.model.silhouette.render(self.T_cam_base @ T_bo, self.K, self.mask.shape)
        overlap = iou(sil, self.mask)
        sunk = 0.0
        if self.support is not None:
            lowest = float((self.model.hull @ T_bo[:3, :3].T)[:, 2].min() + T_bo[2, 3])
            sunk = max(0.0, self.support - lowest)
        cost = rms / 0.0005 + (1.0 - overlap) / 0.02 + max(0.0, sunk - SINK_TOLERANCE) / 0.0005
        return _Found(T_bo=T_bo, rms=rms, iou=overlap, sunk=sunk, cost=cost)


class ClassicalPoseEstimator:
    """PoseEstimator by ICP from table-top hypotheses plus a silhouette check (no weights)."""

    def __init__(self, cache: MeshModelCache | None = None) -> None:
        self._cache = cache or MeshModelCache()

    def _table_top_starts(self, model: MeshModel, data: Mat) -> Mat:
        """T_object_base for each resting orientation x yaw, placed on the cloud: centred in
        x-y on it and with the mesh's top at the cloud's top."""
        top = np.percentile(data[:, 2], 98)
        centre_xy = np.median(data[:, :2], axis=0)
        starts = []
        for R_rest in model.rest_rotations:
            for k in range(YAW_STEPS):
                R = _rot_z(2 * np.pi * k / YAW_STEPS) @ R_rest
                v = model.hull @ R.T  # the hull has the mesh's extremes
                t = np.empty(3)
                t[:2] = centre_xy - (v[:, :2].min(0) + v[:, :2].max(0)) / 2
                t[2] = top - v[:, 2].max()
                T = np.eye(4)
                T[:3, :3], T[:3, 3] = R, t
                starts.append(np.linalg.inv(T))
        return np.array(starts)

    def _prior_starts(self, model: MeshModel, prior: Pose) -> Mat:
        """The prior and its symmetric twins, as T_object_base."""
        T_bo = prior.matrix()
        return np.array([np.linalg.inv(T_bo @ S) for S in model.symmetries])

    def _search(self, starts: Mat, view: _View) -> _Found:
        """Coarse ICP from all starts, fine stage on the best few.

        Distinct coarse results are ranked by depth residual and silhouette together: a flat
        face fits the cloud equally well on any side of a box, only the outline tells which.
        """
        model = view.model
        T, cost = icp_point_to_plane(starts, view.coarse, model, iterations=12)
        # Distinct up to symmetry: a box's upright pose appears once per twin among the starts.
        T_bo = np.linalg.inv(T)
        syms = np.array(model.symmetries)
        distinct: list[int] = []
        twins = np.empty((0, 4, 4))
        for i in np.argsort(cost):
            if len(twins) == 0 or _gaps(T_bo[i], twins).min() > 2.0:
                distinct.append(i)
                twins = np.concatenate([twins, T_bo[i] @ syms])
            if len(distinct) == CANDIDATES:
                break
        ranked = sorted(distinct, key=lambda i: view.judge(T_bo[i], float(np.sqrt(cost[i]))).cost)
        best: _Found | None = None
        for i in ranked[:KEEP]:
            T_ob, rms = refine(T[i], view.data, model, view.outline, view.K, view.T_cam_base)
            found = view.judge(np.linalg.inv(T_ob), rms)
            if best is None or found.cost < best.cost:
                best = found
        assert best is not None
        return best

    def estimate(
        self, frame: RGBDFrame, mask: Mask, mesh: trimesh.Trimesh, prior: Pose | None = None
    ) -> PoseEstimate:
        t0 = time.perf_counter()
        model = self._cache.get(mesh)
        cloud = masked_points(frame, mask.mask)
        if len(cloud) >= MIN_POINTS:
            # Stray points (mask bleeding onto the background) farther than the mesh is big.
            centre = np.median(cloud, axis=0)
            cloud = cloud[np.linalg.norm(cloud - centre, axis=1) < model.diameter]
        if len(cloud) < MIN_POINTS:
            return PoseEstimate(
                pose=prior or Pose.identity(),
                score=0.0,
                iou=0.0,
                residual=float("inf"),
                elapsed=time.perf_counter() - t0,
                accepted=False,
                reason=f"only {len(cloud)} valid depth points in the mask (need {MIN_POINTS})",
            )
        view = _View(frame, mask, model, cloud)
        reason = ""
        if prior is not None:
            found = self._search(self._prior_starts(model, prior), view)
            if found.iou < MIN_SILHOUETTE_IOU:
                reason = f"the prior led to silhouette IoU {found.iou:.2f}; searched globally"
            elif found.sunk > SINK_TOLERANCE:
                reason = (
                    f"the prior led {found.sunk * 1e3:.1f} mm into the surface below; "
                    "searched globally"
                )
        if prior is None or reason:
            found = self._search(self._table_top_starts(model, view.data), view)
        T_bo = found.T_bo
        if prior is not None:
            # Of the symmetric twins, report the one nearest the prior.
            P = prior.matrix()
            T_bo = min(
                (T_bo @ S for S in model.symmetries), key=lambda T: float(_gaps(T, P[None])[0])
            )
        accepted = found.iou >= MIN_SILHOUETTE_IOU
        if not accepted:
            reason = f"silhouette IoU {found.iou:.3f} < {MIN_SILHOUETTE_IOU}"
        return PoseEstimate(
            pose=Pose.from_matrix(T_bo),
            score=float(found.iou * max(0.0, 1.0 - found.rms / 0.002)),
            iou=found.iou,
            residual=found.rms,
            elapsed=time.perf_counter() - t0,
            accepted=accepted,
            reason=reason,
        )


def classical_backend() -> tuple[ColourSegmenter, ClassicalPoseEstimator]:
    """The weight-free pair the perception service serves as `--backend classical`."""
    return ColourSegmenter(), ClassicalPoseEstimator()
