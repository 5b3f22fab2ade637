"""Frustum culling in the camera rig leaves every pixel as it was (colour and depth, to the
bit) while it leaves geoms out: the wrist camera near the parts and the overview."""

from __future__ import annotations

import numpy as np
import pytest

from sim.scenes import make_scene
from sim.sim_robot import SimRobot
from skills.robot import CartesianCommand, Pose

DOWN = np.array([0.0, 1.0, 0.0, 0.0])


@pytest.mark.parametrize("scene", ["lego_stack", "peg_in_hole"])
def test_culled_renders_are_the_same_to_the_bit(scene: str) -> None:
    robot = SimRobot(make_scene(scene), seed=5)
    rig = robot._cameras
    rng = np.random.default_rng(0)
    part = robot.ground_truth.object_pose(robot.scene.pick_object).p
    groups = robot.model.geom_group.copy()
    culled = 0
    try:
        for _ in range(6):
            offset = rng.uniform([-0.05, -0.05, 0.02], [0.05, 0.05, 0.2])
            robot.command(CartesianCommand(target=Pose(part + offset, DOWN)))
            for _ in range(8):
                robot.step()
            for camera in ("wrist", "overview"):
                rig.cull = False
                full = robot.capture(camera)
                rig.cull = True
                cut = robot.capture(camera)
                np.testing.assert_array_equal(cut.rgb, full.rgb)
                np.testing.assert_array_equal(cut.depth, full.depth)
                c = rig.configs[camera]
                culled += int(rig._outside(robot.data, camera, c.width / c.height).sum())
    finally:
        robot.close()
    assert culled > 0  # the wrist views left geoms out
    np.testing.assert_array_equal(robot.model.geom_group, groups)  # put back after each
