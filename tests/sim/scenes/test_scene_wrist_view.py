"""The wrist camera sees the pick object at the pre-grasp pose (segmentation mask)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.scenes import make_scene
from sim.scripted import ScriptedInsertion
from sim.sim_robot import SimRobot
from skills.robot import Pose

# Pixels of a 224 x 224 wrist image: from ~14 cm (camera above the pre-grasp TCP) at 58 deg fov
# a pixel spans ~0.7 mm: the 16 x 32 mm brick covers 820-860 pixels at seeds 0-3 and the peg's
# 20 x 20 mm top 1400; require 500.
MIN_PIXELS = 500


@pytest.mark.parametrize("scene_name", ["lego_stack", "peg_in_hole"])
def test_wrist_image_shows_the_pick_object_at_pre_grasp(scene_name: str) -> None:
    scene = make_scene(scene_name)
    robot = SimRobot(scene, seed=5)
    script = ScriptedInsertion(robot, robot.ground_truth)
    grasp = script.grasp_tcp()
    pre = Pose(grasp.p + np.array([0.0, 0.0, script.config.approach_height]), grasp.q)
    for _ in script.move_to(pre):
        pass
    model, data = robot.model, robot.data
    mujoco.mj_forward(model, data)
    cam = robot.config.wrist
    renderer = mujoco.Renderer(model, cam.height, cam.width)
    renderer.enable_segmentation_rendering()
    renderer.update_scene(data, "wrist")
    seg = renderer.render()
    renderer.close()
    geoms = scene.object_geom_ids(model, scene.pick_object)
    is_geom = seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
    mask = is_geom & np.isin(seg[..., 0], geoms)
    assert mask.sum() > MIN_PIXELS
    # The object is near the image centre (the camera looks along the approach axis).
    rows, cols = np.nonzero(mask)
    centre = np.array([cam.height, cam.width]) / 2
    assert np.linalg.norm(np.array([rows.mean(), cols.mean()]) - centre) < 0.35 * cam.width
    # And it is visible in the RGB frame the robot returns: its colour dominates the mask.
    rgb = robot.capture("wrist").rgb
    colour = rgb[mask].mean(axis=0)
    expected = np.asarray(model.geom_rgba[geoms[0], :3])
    assert np.argmax(colour) == np.argmax(expected)
    robot.close()
