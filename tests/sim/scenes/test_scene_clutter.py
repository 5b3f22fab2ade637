"""Clutter in every scene (distractor boxes near the pick part, a surface mat) and the
out-of-distribution variants built on it: they load and build, their colours are ones the
colour segmenter tells apart, and the classical adapter still finds the pick part and the
target in them (a colour collision would make it segment the wrong blob)."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
import pytest
import trimesh
from project import ROOT
from typer.testing import CliRunner

from crux.cli import app
from crux.problems import Problems
from crux.sim_cell import build_cell
from crux.task import load_task, parse_task
from crux.variants import load_variant
from sim.scenes import make_scene
from sim.scenes.clutter import MAT_THICKNESS
from sim.sim_robot import SimRobot
from skills.detect import Detect
from skills.motion import CartesianMove
from skills.perception.classical import classical_backend
from skills.perception.colour_segmentation import ColourSegmenter, parse_colour
from skills.perception.types import PoseEstimator
from skills.reach import ReachabilityChecker
from skills.task_spec import TaskSpec

SCENES = ("lego_stack", "peg_in_hole", "shelf_stock", "fan_cover")
MPPE_TREE = {
    "lego_stack": "lego_stack_mppe",
    "peg_in_hole": "peg_insert_mppe",
    "shelf_stock": "shelf_stock_mppe",
    "fan_cover": "fan_cover_mppe",
}
VARIANTS = [(task, variant) for task in SCENES for variant in ("distractors", "colours")]
DISTRACTORS = [f"distractor{k}" for k in range(3)]


def _xy(robot: SimRobot, name: str) -> np.ndarray:
    return robot.ground_truth.object_pose(name).p[:2].copy()


@pytest.mark.parametrize("name", SCENES)
def test_distractors_land_around_the_pick_part_and_move_with_the_seed(name: str) -> None:
    scene = make_scene(name, distractors=3)
    assert scene.objects[-3:] == tuple(DISTRACTORS)
    robot = SimRobot(scene, seed=0)
    lo, hi = scene.config.distractor_distance
    try:
        rings = {}
        for seed in (0, 1, 0):
            robot.reset(seed)
            centre = _xy(robot, scene.pick_object)
            ring = np.array([_xy(robot, d) for d in DISTRACTORS])
            gaps = np.linalg.norm(ring - centre, axis=1)
            assert np.all((lo - 5e-4 < gaps) & (gaps < hi + 5e-4)), (seed, gaps)
            for d in DISTRACTORS:  # standing on the table, upright, after the settle
                pose = robot.ground_truth.object_pose(d)
                assert abs(pose.p[2]) < 2e-4 and pose.rotation[2, 2] > 0.999, (d, pose.p)
            rings.setdefault(seed, []).append(ring)
        assert np.allclose(rings[0][0], rings[0][1], atol=1e-4)  # seeded
        assert np.linalg.norm(rings[0][0] - rings[1][0], axis=1).min() > 0.01  # and moved
        for k, d in enumerate(DISTRACTORS):
            rgba = robot.model.geom_rgba[robot.model.geom(d).id]
            assert np.allclose(rgba, scene.config.distractor_rgba[k])
    finally:
        robot.close()


@pytest.mark.parametrize("name", SCENES)
def test_the_mat_raises_the_pick_part_by_its_thickness(name: str) -> None:
    rest = []
    for config in ({}, {"mat_rgba": (0.3, 0.3, 0.3, 1.0)}):
        robot = SimRobot(make_scene(name, **config), seed=3)
        rest.append(robot.ground_truth.object_pose(make_scene(name).pick_object).p)
        robot.close()
    plain, matted = rest
    assert np.allclose(plain[:2], matted[:2], atol=2e-4)  # same draw: the mat adds no randomness
    assert abs(matted[2] - plain[2] - MAT_THICKNESS) < 2e-4, (plain, matted)


def test_clutter_options_are_checked() -> None:
    with pytest.raises(ValueError, match="distractor_rgba"):
        make_scene("peg_in_hole", distractors=2, distractor_rgba=[(0.1, 0.6, 0.2, 1.0)])
    with pytest.raises(ValueError, match="lower bound"):
        make_scene("lego_stack", distractor_distance=(0.09, 0.07))
    with pytest.raises(ValueError):
        make_scene("shelf_stock", mat_rgba=(255, 0, 0, 1))  # channels are 0-1, as in MJCF


def _load(task: str, variant: str) -> tuple[dict[str, Any], TaskSpec]:
    file = ROOT / "tasks" / task / "task.yaml"
    problems = Problems()
    loaded = load_variant(file, variant, problems)
    data, _ = load_task(str(file), problems, variant=loaded)
    assert data is not None and not problems, [str(p) for p in problems]
    return data, parse_task(data)


def _in_range(prompt: str, rgba: np.ndarray) -> bool:
    """Whether a pixel of this (unlit) colour falls in the prompt's segmentation range."""
    pixel = np.uint8(np.round(np.asarray(rgba[:3]) * 255)).reshape(1, 1, 3)
    hsv = cv2.cvtColor(pixel, cv2.COLOR_RGB2HSV)
    return bool(parse_colour(prompt).threshold(hsv)[0, 0])


@pytest.mark.parametrize(("task", "variant"), VARIANTS)
def test_variant_loads_builds_and_its_prompts_take_only_their_object(
    task: str, variant: str
) -> None:
    data, spec = _load(task, variant)
    assert spec.scene is not None
    asked = spec.scene.config
    robot = build_cell(data, seed=0).sim
    try:
        model, scene = robot.model, robot.scene
        assert scene is not None
        bodies = [model.body(i).name for i in range(model.nbody)]
        assert sum(b.startswith("distractor") for b in bodies) == asked.get("distractors", 0)
        if "mat_rgba" in asked:
            assert np.allclose(model.geom_rgba[model.geom("mat").id], asked["mat_rgba"])
        # Every body's colours (each object is one colour) and the surfaces around them.
        colours: dict[str, list[np.ndarray]] = {
            name: list(model.geom_rgba[model.geom_bodyid == model.body(name).id])
            for name in scene.objects
        }
        surfaces = ("table_top", "mat") if "mat_rgba" in asked else ("table_top",)
        colours["surfaces"] = [model.geom_rgba[model.geom(g).id] for g in surfaces]
        for name, obj in spec.objects.items():
            own = colours[name]
            assert all(_in_range(obj.prompt, c) for c in own), (name, obj.prompt)
            others = [c for other, cs in colours.items() if other != name for c in cs]
            assert not any(_in_range(obj.prompt, c) for c in others), (name, obj.prompt)
            assert obj.colour in obj.prompt or obj.prompt.startswith("hsv(")
    finally:
        robot.close()
    tree = str(ROOT / "trees" / f"{MPPE_TREE[task]}.yaml")
    done = CliRunner().invoke(app, ["validate", tree, "--task", task, "--variant", variant])
    assert done.exit_code == 0 and ": ok" in done.output, done.output


@pytest.fixture(scope="module")
def perception() -> tuple[ColourSegmenter, PoseEstimator]:
    """The classical adapter's segmenter and estimator (`make_perception` for `classical`),
    shared so that each mesh's model is built once (the shelf's takes seconds)."""
    return classical_backend()


@pytest.mark.parametrize(("task", "variant"), VARIANTS)
def test_classical_perception_finds_the_pick_part_and_the_target(
    task: str, variant: str, perception: tuple[ColourSegmenter, PoseEstimator]
) -> None:
    data, spec = _load(task, variant)
    assert spec.perception.adapter == "classical"
    robot = build_cell(data, seed=0).sim
    checker = ReachabilityChecker(spec.robot.description, spec.robot.tcp_site)
    try:
        for name in (spec.demonstration.pick_object, spec.demonstration.target_object):
            obj = spec.objects[name]
            detect = Detect(robot, CartesianMove(robot, checker), *perception)
            detect.start(obj.prompt, trimesh.load_mesh(obj.mesh), np.array(obj.search.centre))
            for _ in range(400):
                result = detect.tick()
                if result.done:
                    break
                robot.step()
            assert result.status == "success", (name, result.reason)
            assert detect.pose is not None
            truth = robot.ground_truth.object_pose(name)
            dp = float(np.linalg.norm(detect.pose.p - truth.p))
            symmetry = np.radians(obj.yaw_symmetry_deg)
            dyaw = (detect.pose.yaw - truth.yaw) % symmetry
            dyaw = min(dyaw, symmetry - dyaw)
            assert dp < 3e-3 and dyaw < np.radians(3.0), (name, dp, np.degrees(dyaw))
    finally:
        robot.close()
