"""Classical pose estimation on fine views (~10 cm) rendered by MuJoCo with D405-like noise.

Issue 4's bar: within 1 mm and 3.3 degrees in at least 90 % of trials. Errors are measured
up to the object's symmetries (written down from the geometry in perception_scene).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import perception_scene as ps
import pytest

from skills.perception.classical import ClassicalPoseEstimator
from skills.perception.colour_segmentation import ColourSegmenter
from skills.perception.mesh_model import build_mesh_model
from skills.perception.types import Mask, PoseEstimator
from skills.robot import Pose

OBJECTS = {"brick": (ps.brick, ps.peg), "peg": (ps.peg, ps.brick)}


@pytest.fixture(scope="module", params=sorted(OBJECTS))
def scene(request: pytest.FixtureRequest) -> ps.FineViewScene:
    target, distractor = OBJECTS[request.param]
    return ps.FineViewScene(target(), distractor())


@pytest.fixture(scope="module")
def estimator() -> ClassicalPoseEstimator:
    return ClassicalPoseEstimator()


def _mask(view: ps.View, obj: ps.SceneObject) -> Mask:
    masks = ColourSegmenter().segment(view.frame.rgb, obj.prompt)
    assert masks, "the target must be found"
    return masks[0]


def test_estimator_is_a_pose_estimator() -> None:
    assert isinstance(ClassicalPoseEstimator(), PoseEstimator)


@pytest.mark.parametrize(
    ("make", "expected"), [(ps.brick, ps.BRICK_SYMMETRIES), (ps.peg, ps.PEG_SYMMETRIES)]
)
def test_symmetries_found_are_those_of_the_geometry(
    make: Callable[[], ps.SceneObject], expected: list[Pose]
) -> None:
    found = build_mesh_model(make().mesh).symmetries
    assert len(found) == len(expected)
    for T in found:
        gaps = [Pose.from_matrix(T).distance(S) for S in expected]
        assert min(g[0] + g[1] for g in gaps) < 1e-6


def test_fine_views_meet_the_accuracy_bar(
    scene: ps.FineViewScene, estimator: ClassicalPoseEstimator
) -> None:
    obj = scene.target
    hits = []
    for seed in range(10):
        view = scene.random_view(seed)
        est = estimator.estimate(view.frame, _mask(view, obj), obj.mesh)
        hit = ps.within(ps.pose_error(est.pose, view.truth, obj.symmetries))
        hits.append(hit)
        if hit:
            assert est.accepted and est.iou >= 0.9 and est.residual < 0.5e-3, est
    assert sum(hits) >= 9, hits


def test_prior_picks_the_symmetric_twin_nearest_it(
    scene: ps.FineViewScene, estimator: ClassicalPoseEstimator
) -> None:
    """A prior near the second symmetry of the truth (the brick turned 180 degrees, the peg
    a quarter turn), off by 2 mm and 6 degrees: the answer is that twin, not the first."""
    obj = scene.target
    view = scene.random_view(40)
    twin = view.truth @ obj.symmetries[1]
    off = Pose.from_xyz_rpy([0.002, -0.001, 0.0], [0.0, 0.0, np.deg2rad(6)])
    prior = Pose(twin.p + off.p, (off @ Pose(np.zeros(3), twin.q)).q)
    est = estimator.estimate(view.frame, _mask(view, obj), obj.mesh, prior=prior)
    dp, dr = est.pose.distance(twin)
    assert dp < 1e-3 and dr < np.deg2rad(3.3), (dp, np.degrees(dr))
    assert est.accepted and est.reason == ""


def test_a_prior_that_leads_nowhere_falls_back_to_the_full_search(
    scene: ps.FineViewScene, estimator: ClassicalPoseEstimator
) -> None:
    obj = scene.target
    view = scene.random_view(43)
    wrong = Pose.from_xyz_rpy(view.truth.p + [0.03, -0.02, 0.0], [0.0, 0.0, 1.0])
    est = estimator.estimate(view.frame, _mask(view, obj), obj.mesh, prior=wrong)
    assert "searched globally" in est.reason
    assert est.accepted and ps.within(ps.pose_error(est.pose, view.truth, obj.symmetries))


def test_an_upside_down_prior_is_not_kept(
    scene: ps.FineViewScene, estimator: ClassicalPoseEstimator
) -> None:
    """A coarse view can take a brick for upside down (a 180 degree stud flip); the fine view
    must not keep that just because it was the prior: it sinks the studs into the table."""
    obj = scene.target
    view = scene.random_view(44)
    centre = obj.mesh.bounds.mean(axis=0)
    flip = Pose.from_rotation(np.diag([1.0, -1.0, -1.0]), 2 * centre * [0, 0, 1])
    prior = view.truth @ flip
    est = estimator.estimate(view.frame, _mask(view, obj), obj.mesh, prior=prior)
    assert est.accepted and ps.within(ps.pose_error(est.pose, view.truth, obj.symmetries))
    if obj.name == "brick":  # for the peg the flip is a symmetry: the prior was right
        assert "into the surface below; searched globally" in est.reason


def test_an_occluded_mask_is_flagged(
    scene: ps.FineViewScene, estimator: ClassicalPoseEstimator
) -> None:
    """Half the object hidden (say by a finger): no pose of the whole mesh fits that outline."""
    obj = scene.target
    view = scene.random_view(41)
    mask = _mask(view, obj)
    x0, _, x1, _ = mask.bbox
    half = mask.mask.copy()
    half[:, (x0 + x1) // 2 :] = False
    est = estimator.estimate(view.frame, Mask.from_bool(half, 1.0, obj.prompt), obj.mesh)
    assert not est.accepted
    assert est.iou < 0.9 and "silhouette IoU" in est.reason


def test_a_mask_without_depth_is_flagged(
    scene: ps.FineViewScene, estimator: ClassicalPoseEstimator
) -> None:
    obj = scene.target
    view = scene.random_view(42)
    frame = dataclasses.replace(view.frame, depth=np.zeros_like(view.frame.depth))
    est = estimator.estimate(frame, _mask(view, obj), obj.mesh)
    assert not est.accepted and "depth points" in est.reason
