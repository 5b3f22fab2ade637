"""The sim variants in the real cell: a 2x2 brick and a round peg go in under the scripted
ground-truth routine, and ground truth judges the 2x2 by the studs under it."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sim.scenes import make_scene
from sim.scenes.lego_stack import HEIGHT, PITCH, STUD_H
from sim.scripted import ScriptedInsertion
from sim.sim_robot import SimRobot

BRICK_2X2 = {"brick_size": "2x2", "brick_mass": 0.0011, "brick_rgba": (0.85, 0.1, 0.6, 1.0)}


@pytest.mark.parametrize(
    ("scene", "config"),
    [("lego_stack", BRICK_2X2), ("peg_in_hole", {"peg_shape": "round"})],
)
def test_scripted_insertion_of_the_variant_parts(scene: str, config: dict) -> None:
    robot = SimRobot(make_scene(scene, **config), seed=0)
    results = []
    for seed in (0, 1):
        robot.reset(seed)
        results.append(ScriptedInsertion(robot, robot.ground_truth).run())
    robot.close()
    assert all(o.success for o in results), results


def test_round_hole_is_a_ring_of_boxes_tangent_to_the_bore() -> None:
    scene = make_scene("peg_in_hole", peg_shape="round", hole_segments=32)
    robot = SimRobot(scene, seed=0)
    model = robot.model  # type: ignore[attr-defined]
    ring = [model.geom(f"hole_ring{k}") for k in range(32)]
    peg = model.geom("peg")
    assert peg.type[0] == mujoco.mjtGeom.mjGEOM_CYLINDER
    c = scene.config
    for g in ring:  # each inner face 0.1 mm outside the peg, facing the axis
        radial = math.hypot(g.pos[0], g.pos[1])
        assert radial - g.size[0] == pytest.approx(c.peg_side / 2 + c.clearance, abs=1e-9)
    robot.close()
    with pytest.raises(ValueError, match="no chamfer"):
        make_scene("peg_in_hole", peg_shape="round", chamfer=0.001)
    with pytest.raises(ValueError):
        make_scene("peg_in_hole", peg_shape="round", hole_segments=12)  # at least 24


def test_a_2x2_seated_off_centre_is_not_the_goal() -> None:
    robot = SimRobot(make_scene("lego_stack", **BRICK_2X2), seed=0)
    model, data = robot.model, robot.data  # type: ignore[attr-defined]
    scene = robot.ground_truth.scene
    base = scene.object_pose(model, data, "base_brick")
    for shift, clicked in ((0.0, True), (PITCH, False)):
        # Seated pose (bottom on the base's top) shifted along the base's long axis: every
        # hole still sits on a stud, but one pitch off, two of them on the outer studs.
        p = base.apply(np.array([shift, 0.0, HEIGHT]))
        scene.set_pick_pose(model, data, p, base.yaw)
        mujoco.mj_forward(model, data)
        outcome = scene.outcome(model, data)
        assert outcome.success is clicked, (shift, outcome)
        assert outcome.depth_residual < STUD_H
    robot.close()
