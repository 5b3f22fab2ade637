"""The `foundationpose` backend: NVlabs FoundationPose behind the PoseEstimator protocol.

FoundationPose is CUDA-only, ships no pip package and needs its weights (Google Drive / NGC,
non-commercial licence), so it runs on a GPU host inside the perception service. This module
calls its API when it is importable (FoundationPose's repository on PYTHONPATH with its
built extensions and weights) and otherwise fails at construction, saying what to install.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import trimesh

from skills.perception.mesh_model import mesh_key
from skills.perception.silhouette import SilhouetteShape, iou
from skills.perception.types import MIN_SILHOUETTE_IOU, Mask, PoseEstimate
from skills.robot import Pose, RGBDFrame

INSTALL_HELP = (
    "the foundationpose backend needs NVlabs FoundationPose importable on a CUDA host: clone "
    "https://github.com/NVlabs/FoundationPose, build its extensions (mycpp, nvdiffrast) as its "
    "README says or use its Docker image, put its weights under weights/, and add the "
    "repository to PYTHONPATH; missing here: {missing}"
)
REGISTER_ITERATIONS, TRACK_ITERATIONS = 5, 2


def _import_foundationpose() -> dict[str, Any]:
    try:
        import nvdiffrast.torch as dr
        import torch
        from estimater import FoundationPose
        from learning.training.predict_pose_refine import PoseRefinePredictor
        from learning.training.predict_score import ScorePredictor
    except ImportError as e:
        raise RuntimeError(INSTALL_HELP.format(missing=e.name or str(e))) from e
    if not torch.cuda.is_available():
        raise RuntimeError(INSTALL_HELP.format(missing="a CUDA device (torch sees none)"))
    return {
        "FoundationPose": FoundationPose,
        "ScorePredictor": ScorePredictor,
        "PoseRefinePredictor": PoseRefinePredictor,
        "glctx": dr.RasterizeCudaContext(),
        "torch": torch,
    }


class FoundationPoseEstimator:
    """PoseEstimator: FoundationPose `register` without a prior, `track_one` from the prior."""

    def __init__(self) -> None:
        self._api = _import_foundationpose()
        self._scorer = self._api["ScorePredictor"]()
        self._refiner = self._api["PoseRefinePredictor"]()
        self._estimators: dict[str, Any] = {}
        self._silhouettes: dict[str, SilhouetteShape] = {}

    def _for_mesh(self, mesh: trimesh.Trimesh, key: str) -> Any:
        if key not in self._estimators:
            self._silhouettes[key] = SilhouetteShape.from_mesh(mesh)
            self._estimators[key] = self._api["FoundationPose"](
                model_pts=np.asarray(mesh.vertices),
                model_normals=np.asarray(mesh.vertex_normals),
                mesh=mesh,
                scorer=self._scorer,
                refiner=self._refiner,
                glctx=self._api["glctx"],
            )
        return self._estimators[key]

    def estimate(
        self, frame: RGBDFrame, mask: Mask, mesh: trimesh.Trimesh, prior: Pose | None = None
    ) -> PoseEstimate:
        t0 = time.perf_counter()
        key = mesh_key(mesh)
        est = self._for_mesh(mesh, key)
        depth = frame.depth.astype(np.float32)
        if prior is None:
            T_cam_obj = est.register(
                K=frame.K,
                rgb=frame.rgb,
                depth=depth,
                ob_mask=mask.mask,
                iteration=REGISTER_ITERATIONS,
            )
        else:
            T_cam_prior = (frame.camera_pose.inv() @ prior).matrix()
            torch = self._api["torch"]
            est.pose_last = torch.as_tensor(T_cam_prior, dtype=torch.float32, device="cuda")
            T_cam_obj = est.track_one(
                rgb=frame.rgb, depth=depth, K=frame.K, iteration=TRACK_ITERATIONS
            )
        T_cam_obj = np.asarray(T_cam_obj, dtype=float).reshape(4, 4)
        sil = self._silhouettes[key].render(T_cam_obj, frame.K, mask.mask.shape)
        overlap = iou(sil, mask.mask)
        accepted = overlap >= MIN_SILHOUETTE_IOU
        return PoseEstimate(
            pose=frame.camera_pose @ Pose.from_matrix(T_cam_obj),
            score=overlap,
            iou=overlap,
            residual=float("nan"),
            elapsed=time.perf_counter() - t0,
            accepted=accepted,
            reason="" if accepted else f"silhouette IoU {overlap:.3f} < {MIN_SILHOUETTE_IOU}",
        )
