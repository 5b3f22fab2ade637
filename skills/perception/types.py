"""What perception hands to skills: masks, pose estimates, and the two protocols.

Every backend (`skills.perception.registry`) implements `Segmenter` and/or `PoseEstimator`,
so a task spec can swap them without touching a skill.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
import trimesh
from numpy.typing import NDArray

from skills.robot import Pose, RGBDFrame

MIN_SILHOUETTE_IOU = 0.9
"""Below this silhouette IoU a pose is flagged as not accepted (flips, slides)."""


@dataclass(frozen=True)
class Mask:
    """One object instance in an image.

    `bbox` is (x0, y0, x1, y1) in pixels, x1/y1 exclusive; `score` in [0, 1], higher is
    more confident; `label` says what was asked for.
    """

    mask: NDArray[np.bool_]  # (H, W)
    score: float
    bbox: tuple[int, int, int, int]
    label: str

    def __post_init__(self) -> None:
        m = np.asarray(self.mask, dtype=bool)
        if m.ndim != 2:
            raise ValueError(f"mask must be 2-D (H, W), got shape {m.shape}")
        object.__setattr__(self, "mask", m)
        object.__setattr__(self, "bbox", tuple(int(v) for v in self.bbox))
        object.__setattr__(self, "score", float(self.score))

    @property
    def area(self) -> int:
        return int(self.mask.sum())

    @staticmethod
    def from_bool(mask: NDArray[np.bool_], score: float, label: str) -> Mask:
        """Build a Mask, deriving the bbox from the mask's pixels."""
        ys, xs = np.nonzero(mask)
        if xs.size == 0:
            raise ValueError("mask is empty")
        bbox = (int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1)
        return Mask(mask=mask, score=score, bbox=bbox, label=label)


@dataclass(frozen=True)
class PoseEstimate:
    """An object's pose in the BASE frame (T_base_object, the mesh's own frame) and its quality.

    `accepted` is False when the result must not be trusted (silhouette IoU below
    `MIN_SILHOUETTE_IOU`, too few depth points, ...); `reason` then says why. An accepted
    result may carry a note too (a prior that was ignored because it led nowhere).
    """

    pose: Pose
    score: float  # [0, 1]: combines silhouette IoU and depth residual
    iou: float  # silhouette IoU of the mesh at `pose` against the mask
    residual: float  # RMS distance of the inlier depth points to the mesh surface, m
    elapsed: float  # wall time of the estimate, s
    accepted: bool
    reason: str = ""


@runtime_checkable
class Segmenter(Protocol):
    """Finds instances of a prompted object in a colour image."""

    def segment(self, rgb: NDArray[np.uint8], prompt: str) -> list[Mask]:
        """All instances found, best first; an empty list when nothing matches."""
        ...


@runtime_checkable
class PoseEstimator(Protocol):
    """Estimates the 6D pose of a masked object with a known mesh (metres, object frame)."""

    def estimate(
        self,
        frame: RGBDFrame,
        mask: Mask,
        mesh: trimesh.Trimesh,
        prior: Pose | None = None,
    ) -> PoseEstimate:
        """Pose in the base frame; `prior` (a coarse estimate) keeps the search near it."""
        ...
