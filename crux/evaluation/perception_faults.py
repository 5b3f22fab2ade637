"""Perception with injected faults: a Segmenter and PoseEstimator around any adapter.

What a task spec's `perception_dropout` and `perception_outlier` faults ask for, on top of
whatever adapter the task names (the oracle included): each call is hit with the fault's
probability, at most `count` calls per run. A dropout returns no mask (`no_mask`) or an estimate
that is not accepted (`rejected`); an outlier moves the estimate by a random offset (size drawn
in `trans_mm`, random direction) and rotation (`rot_deg`, random axis). Every hit is reported
through `log(kind, detail)`.

A frame that arrived empty (all-zero colour, as `camera_dropout` makes them) yields no mask,
whatever the adapter would say: the oracle segments from ground truth and would not notice.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import trimesh
from numpy.typing import NDArray

from crux.evaluation.fault_models import PerceptionDropout, PerceptionFault, PerceptionOutlier
from skills.perception.types import Mask, PoseEstimate, PoseEstimator, Segmenter
from skills.robot import Pose, RGBDFrame


class FaultyPerception:
    """`segmenter` and `estimator` with `faults` applied (see module docstring)."""

    def __init__(
        self,
        segmenter: Segmenter,
        estimator: PoseEstimator,
        faults: Sequence[PerceptionFault],
        seed: int,
        log: Callable[[str, str], None],
    ) -> None:
        self.segmenter, self.estimator = segmenter, estimator
        self.faults = list(faults)
        self.log = log
        self._rng = np.random.default_rng(seed)
        self._hits = [0] * len(self.faults)

    def _hit(self, applies: Callable[[PerceptionFault], bool]) -> PerceptionFault | None:
        """The first fault that applies to this call and hits it (each drawn once per call)."""
        for i, f in enumerate(self.faults):
            if applies(f) and self._hits[i] < f.count and self._rng.random() < f.probability:
                self._hits[i] += 1
                return f
        return None

    def segment(self, rgb: NDArray[np.uint8], prompt: str) -> list[Mask]:
        if not rgb.any():
            return []  # an empty frame shows nothing
        f = self._hit(lambda f: isinstance(f, PerceptionDropout) and f.mode == "no_mask")
        if isinstance(f, PerceptionDropout):  # a hit is one (the test above)
            self.log(f.type, f"no mask for '{prompt}'")
            return []
        return self.segmenter.segment(rgb, prompt)

    def estimate(
        self,
        frame: RGBDFrame,
        mask: Mask,
        mesh: trimesh.Trimesh,
        prior: Pose | None = None,
    ) -> PoseEstimate:
        est = self.estimator.estimate(frame, mask, mesh, prior)
        f = self._hit(
            lambda f: (
                isinstance(f, PerceptionOutlier)
                or (isinstance(f, PerceptionDropout) and f.mode == "rejected")
            )
        )
        if isinstance(f, PerceptionDropout):
            self.log(f.type, f"estimate of '{mask.label}' rejected")
            return PoseEstimate(
                est.pose, 0.0, est.iou, est.residual, est.elapsed, False, "injected dropout"
            )
        if isinstance(f, PerceptionOutlier):
            dp = self._direction() * self._rng.uniform(*f.trans_mm) * 1e-3
            angle = np.radians(self._rng.uniform(*f.rot_deg))
            turn = Pose.from_matrix(_axis_angle(self._direction(), angle))
            pose = Pose(est.pose.p + dp, (turn @ Pose(np.zeros(3), est.pose.q)).q)
            self.log(
                f.type,
                f"estimate of '{mask.label}' moved {np.linalg.norm(dp) * 1e3:.1f} mm, "
                f"turned {np.degrees(angle):.1f} deg",
            )
            return PoseEstimate(
                pose, est.score, est.iou, est.residual, est.elapsed, est.accepted, est.reason
            )
        return est

    def _direction(self) -> NDArray:
        v = self._rng.normal(size=3)
        return v / np.linalg.norm(v)

    def close(self) -> None:
        """Close the wrapped adapters (once each)."""
        for inner in {id(a): a for a in (self.segmenter, self.estimator)}.values():
            close = getattr(inner, "close", None)
            if callable(close):
                close()


def _axis_angle(axis: NDArray, angle: float) -> NDArray:
    """4x4 rotation by `angle` about the unit `axis` (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)
    return T
