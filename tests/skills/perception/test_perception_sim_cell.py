"""The classical adapter on the simulated cell's own wrist camera (224x224, D405-like).

The scenes' meshes, colours and camera are those `sim/` builds; the hand is brought above the
pick object as a detect skill would, and the estimate is compared with the simulator's ground
truth (read here, by the test, never by the adapter).
"""

from __future__ import annotations

import numpy as np
import pytest

from sim.scenes import make_scene
from sim.sim_robot import SimRobot
from skills.perception.classical import ClassicalPoseEstimator
from skills.perception.colour_segmentation import ColourSegmenter
from skills.perception.mesh_model import build_mesh_model
from skills.robot import CartesianCommand, Pose


@pytest.mark.parametrize(
    ("scene_name", "obj", "prompt", "height"),
    [("lego_stack", "brick", "red brick", 0.05), ("peg_in_hole", "peg", "orange peg", 0.08)],
)
def test_wrist_view_pose_is_within_1mm_3deg(
    scene_name: str, obj: str, prompt: str, height: float
) -> None:
    scene = make_scene(scene_name)
    robot = SimRobot(scene=scene, seed=0)
    mesh = scene.object_mesh(obj)
    symmetries = [Pose.from_matrix(S) for S in build_mesh_model(mesh).symmetries]
    estimator = ClassicalPoseEstimator()
    try:
        for seed in (1, 2):
            robot.reset(seed=seed)
            truth = robot.ground_truth.object_pose(obj)
            above = Pose(truth.p + np.array([0.0, 0.0, height]), robot.state().ee_pose.q)
            robot.command(CartesianCommand(target=above))
            for _ in range(30):
                robot.step()
            frame = robot.capture("wrist")
            masks = ColourSegmenter().segment(frame.rgb, prompt)
            assert masks, f"no {prompt} in the wrist view"
            est = estimator.estimate(frame, masks[0], mesh)
            errors = [(truth @ s).distance(est.pose) for s in symmetries]
            dp, dr = min(errors, key=lambda e: e[0] / 1e-3 + e[1] / np.deg2rad(3.3))
            assert est.accepted, est.reason
            assert dp < 1e-3 and dr < np.deg2rad(3.3), (seed, dp, np.degrees(dr))
    finally:
        robot.close()
