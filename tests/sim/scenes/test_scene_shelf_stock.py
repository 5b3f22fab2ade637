"""Shelf stocking: the gap between free neighbours alone on a table plane, the scripted stocking
in the cell, the Gymnasium env and the trees."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium
import mujoco
import numpy as np
import pytest
import trimesh
import yaml
from project import ROOT
from scripted_check import scripted_insertion_succeeds
from typer.testing import CliRunner

import sim.envs  # noqa: F401  (registers the env ids)
from crux.cli import app
from sim.scenes import ShelfStock, make_scene
from sim.scenes.base import PlacementCheck
from sim.scenes.standalone import standalone_model


def _dropped(dx: float) -> tuple[ShelfStock, mujoco.MjModel, mujoco.MjData, PlacementCheck]:
    """The salt box let go 3 mm above the neighbours' tops, `dx` along the row from the gap."""
    scene = ShelfStock()
    model, data = standalone_model(scene)
    c = scene.config
    sx, sy, _ = c.shelf_pose
    top = c.board + c.neighbour_height + 0.003
    scene.set_pick_pose(model, data, np.array([sx + dx, sy, top]), 0.0)
    mujoco.mj_forward(model, data)
    for _ in range(1500):
        mujoco.mj_step(model, data)
    return scene, model, data, scene.outcome(model, data)


def test_box_over_the_gap_drops_in_and_counts_as_stocked() -> None:
    _, _, _, outcome = _dropped(0.0)
    assert outcome.success and not outcome.partial, outcome
    assert outcome.depth_residual < 1e-4 and outcome.tilt < 0.01


def test_box_on_a_neighbour_is_partial() -> None:
    scene, _, _, outcome = _dropped(ShelfStock().config.box_size[0] + 0.0015)
    assert outcome.partial and not outcome.success, outcome
    assert abs(outcome.depth_residual - scene.config.neighbour_height) < 1e-3, outcome


def test_box_8_mm_off_lands_on_the_edge_and_tips_partial() -> None:
    # 8 mm > the 1.5 mm clearance: one bottom edge lands on a neighbour, the box tips over.
    _, _, _, outcome = _dropped(0.008)
    assert outcome.partial and not outcome.success, outcome
    assert outcome.tilt > 0.3, outcome


def test_box_on_the_table_is_neither() -> None:
    scene = ShelfStock()
    model, data = standalone_model(scene)
    mujoco.mj_forward(model, data)
    outcome = scene.outcome(model, data)
    assert not outcome.success and not outcome.partial, outcome


def test_neighbours_slide_past_their_friction_and_stop_at_the_upright() -> None:
    scene = ShelfStock()
    c = scene.config
    weight = c.neighbour_mass * 9.81
    moved = []
    for push in (0.5 * c.friction * weight, 3.0 * c.friction * weight):
        model, data = standalone_model(scene)
        mujoco.mj_forward(model, data)
        start = data.body("left_box").xpos.copy()
        data.xfrc_applied[model.body("left_box").id, 0] = push  # outward, toward the upright
        for _ in range(1000):
            mujoco.mj_step(model, data)
        moved.append(float(data.body("left_box").xpos[0] - start[0]))
    assert abs(moved[0]) < 1e-4, moved  # static friction holds it
    assert abs(moved[1] - c.slack) < 2e-4, moved  # slid across the slack to the upright


def test_scripted_stocking_succeeds_and_the_grasp_holds() -> None:
    scripted_insertion_succeeds("shelf_stock", "salt_box", (0, 1, 2))


def test_gym_env_lowers_the_box_into_the_gap() -> None:
    env = gymnasium.make(
        "crux/ShelfStock-Insert-v0",
        config={"start_offset": 0.0, "start_yaw_offset": 0.0, "reward_source": "ground_truth"},
    )
    _, info = env.reset(seed=0)
    assert not info["gt_success"]
    done, steps = False, 0
    while not done and steps < 150:  # a_z = -1: down at 2 cm/s, then press 10 N in contact
        _, _, term, trunc, info = env.step(np.array([0.0, 0.0, -1.0, 0.0], np.float32))
        done, steps = term or trunc, steps + 1
    env.close()
    assert info["gt_success"], info


def test_meshes_match_the_scene_and_the_trees_validate() -> None:
    scene = ShelfStock()
    for name in ("salt_box", "shelf"):
        stored = trimesh.load(ROOT / "tasks" / "shelf_stock" / "meshes" / f"{name}.stl")
        assert np.allclose(stored.bounds, scene.object_mesh(name).bounds, atol=1e-6)
    box = scene.object_mesh("salt_box").bounds
    assert np.allclose(box[1] - box[0], [0.04, 0.05, 0.07], atol=1e-6)
    trees = [str(ROOT / "trees" / f"shelf_stock_{kind}.yaml") for kind in ("mppe", "collect")]
    done = CliRunner().invoke(app, ["validate", *trees, "--task", "shelf_stock"])
    assert done.exit_code == 0, done.output
    assert done.output.count(": ok") == 2


def test_bad_config_is_rejected() -> None:
    with pytest.raises(ValueError):
        make_scene("shelf_stock", clearance=-0.001)


def test_demo_record_derives_the_waypoints_from_the_stocking(tmp_path: Path) -> None:
    task = tmp_path / "tasks" / "shelf_stock"
    task.mkdir(parents=True)
    (task / "task.yaml").write_text((ROOT / "tasks" / "shelf_stock" / "task.yaml").read_text())
    (tmp_path / "sim").symlink_to(ROOT / "sim")  # the spec's robot: ../../sim/assets/fr3.xml
    done = CliRunner().invoke(app, ["demo", "record", str(task / "task.yaml")])
    assert done.exit_code == 0, done.output
    assert json.loads((task / "demo" / "events.json").read_text())["outcome"]["success"]
    way = yaml.safe_load((task / "demo" / "waypoints.yaml").read_text())
    c = ShelfStock().config
    # Inserted: the box's bottom on the board, in the gap; carried in above the neighbours.
    assert abs(way["insert"]["p"][2] - c.board) < 5e-4, way["insert"]
    assert np.linalg.norm(way["insert"]["p"][:2]) < c.clearance, way["insert"]
    assert way["preinsert"]["p"][2] > c.board + c.neighbour_height, way["preinsert"]
    assert abs(way["grasp"]["p"][2] - c.grasp_height) < 1.5e-3, way["grasp"]
