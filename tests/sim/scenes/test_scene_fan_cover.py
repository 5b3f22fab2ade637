"""Fan cover: the snap latch alone on a table plane, the scripted press in the cell, the hard
variant, the Gymnasium env and the trees."""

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
from sim.scenes import FanCover, make_scene
from sim.scenes.clutter import MAT_THICKNESS
from sim.scenes.standalone import standalone_model
from sim.scripted import ScriptedInsertion
from sim.sim_robot import SimRobot

HARD = {"distractors": 3, "mat_rgba": (0.55, 0.6, 0.7, 1.0), "base_rgba": (0.75, 0.15, 0.55, 1)}


def _resting(scene: FanCover) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The cover set down over the studs from 7.5 mm above the base and left to settle."""
    model, data = standalone_model(scene)
    bx, by, _ = scene.config.base_pose
    scene.set_pick_pose(model, data, np.array([bx, by, 2 * scene.config.base_half[2] + 0.0075]), 0)
    mujoco.mj_forward(model, data)
    for _ in range(500):
        mujoco.mj_step(model, data)
    return model, data


def _ramp(scene: FanCover, model: mujoco.MjModel, data: mujoco.MjData, sign: float) -> float:
    """Ramp a vertical force on the cover at 10 N/s (sign -1 down, +1 up) until it snaps in
    (down) or rises 2 mm off the base (up); the force then, inf if it never did."""
    bid = model.body("cover").id
    for i in range(int(8.0 / model.opt.timestep)):
        force = 10.0 * i * model.opt.timestep
        data.xfrc_applied[bid, 2] = sign * force
        mujoco.mj_step(model, data)
        o = scene.outcome(model, data)
        if (sign < 0 and o.success) or (sign > 0 and o.depth_residual > 2e-3):
            data.xfrc_applied[bid, 2] = 0.0
            return force
    return float("inf")


def test_cover_set_down_rests_on_the_hooks_then_snaps_under_a_deliberate_press() -> None:
    scene = FanCover()
    c = scene.config
    model, data = _resting(scene)
    rest = scene.outcome(model, data)
    # On the catch ramps: plate + twice the catch reach - the gap above the base (5.9 mm),
    # the holes already over the 8 mm studs: placed, not snapped.
    assert rest.partial and not rest.success, rest
    expected = c.plate + 2 * c.catch - c.hook_gap
    assert abs(rest.depth_residual - expected) < 5e-4, rest
    # Spring at full deflection k (reach - gap + preload) = 5.4 N per hook; a 45 degree ramp
    # with friction 0.3 needs (1 + mu) / (1 - mu) = 1.86 times that down: ~20 N for two hooks.
    snap = _ramp(scene, model, data, -1.0)
    assert 10.0 < snap < 30.0, snap
    for _ in range(300):  # released
        mujoco.mj_step(model, data)
    latched = scene.outcome(model, data)
    assert latched.success and not latched.partial, latched
    assert np.all(scene.hook_deflection(model, data) < c.snap_tol)
    # The catches' lower faces hold it: it takes a pull of the same order to get it off.
    assert 10.0 < _ramp(scene, model, data, 1.0) < 30.0


def test_stiffer_hooks_need_a_harder_press() -> None:
    soft = FanCover(hook_stiffness=2000.0)
    stiff = FanCover(hook_stiffness=8000.0)
    forces = [_ramp(s, *_resting(s), -1.0) for s in (soft, stiff)]
    assert forces[0] < 0.75 * forces[1], forces


def test_cover_off_the_studs_or_on_the_table_is_neither() -> None:
    scene = FanCover()
    model, data = standalone_model(scene)
    mujoco.mj_forward(model, data)
    on_table = scene.outcome(model, data)
    assert not on_table.success and not on_table.partial
    bx, by, _ = scene.config.base_pose
    top = 2 * scene.config.base_half[2]
    # 6 mm along x: the plate lands on the stud tops, holes beside them.
    scene.set_pick_pose(model, data, np.array([bx + 0.006, by, top + 0.0085]), 0.0)
    for _ in range(500):
        mujoco.mj_step(model, data)
    beside = scene.outcome(model, data)
    assert not beside.success and not beside.partial, beside
    assert beside.depth_residual > scene.config.stud_height - 5e-4


def test_scripted_press_snaps_the_cover_and_the_grasp_holds() -> None:
    scripted_insertion_succeeds("fan_cover", "cover", (0, 1))


def test_hard_variant_places_distractors_near_the_cover_and_stays_doable() -> None:
    scene = make_scene("fan_cover", **HARD)
    robot = SimRobot(scene, seed=4)
    truth = robot.ground_truth
    cover = truth.object_pose("cover").p
    assert abs(cover[2] - MAT_THICKNESS) < 2e-4  # on the 1 mm mat
    ring = [np.linalg.norm(truth.object_pose(f"distractor{k}").p[:2] - cover[:2]) for k in range(3)]
    assert all(0.069 < r < 0.091 for r in ring), ring
    first = [truth.object_pose(f"distractor{k}").p.copy() for k in range(3)]
    robot.reset(4)
    again = [truth.object_pose(f"distractor{k}").p for k in range(3)]
    assert np.allclose(first, again, atol=1e-4)  # seeded
    assert ScriptedInsertion(robot, truth).run().success
    robot.close()


def test_gym_env_presses_the_cover_home() -> None:
    env = gymnasium.make(
        "crux/FanCover-Insert-v0", config={"start_offset": 0.0, "start_yaw_offset": 0.0}
    )
    _, info = env.reset(seed=0)
    assert not info["gt_success"] and not info["gt_partial"]
    done, steps = False, 0
    while not done and steps < 60:  # a_z = -1: press with the scene's 20 N once in contact
        _, _, term, trunc, info = env.step(np.array([0.0, 0.0, -1.0, 0.0], np.float32))
        done, steps = term or trunc, steps + 1
    env.close()
    assert info["gt_success"], info


def test_meshes_match_the_scene_and_the_trees_validate() -> None:
    scene = FanCover()
    for name in ("cover", "base"):
        stored = trimesh.load(ROOT / "tasks" / "fan_cover" / "meshes" / f"{name}.stl")
        assert np.allclose(stored.bounds, scene.object_mesh(name).bounds, atol=1e-6)
    cover = scene.object_mesh("cover").bounds
    assert np.allclose(cover[1] - cover[0], [0.056, 0.056, 0.025], atol=1e-6)
    trees = [str(ROOT / "trees" / f"fan_cover_{kind}.yaml") for kind in ("mppe", "collect")]
    for extra in ([], ["--variant", "hard"]):
        done = CliRunner().invoke(app, ["validate", *trees, "--task", "fan_cover", *extra])
        assert done.exit_code == 0, done.output
        assert done.output.count(": ok") == 2


@pytest.mark.parametrize("bad", [{"distractors": 4}, {"hook_stiffness": 0.0}])
def test_bad_config_is_rejected(bad: dict) -> None:
    with pytest.raises(ValueError):
        make_scene("fan_cover", **bad)


def test_demo_record_derives_the_waypoints_from_the_snap(tmp_path: Path) -> None:
    task = tmp_path / "tasks" / "fan_cover"
    task.mkdir(parents=True)
    (task / "task.yaml").write_text((ROOT / "tasks" / "fan_cover" / "task.yaml").read_text())
    (tmp_path / "sim").symlink_to(ROOT / "sim")  # the spec's robot: ../../sim/assets/fr3.xml
    done = CliRunner().invoke(app, ["demo", "record", str(task / "task.yaml")])
    assert done.exit_code == 0, done.output
    events = json.loads((task / "demo" / "events.json").read_text())
    assert events["outcome"]["success"] and events["press_force"] == 20.0
    way = yaml.safe_load((task / "demo" / "waypoints.yaml").read_text())
    c = FanCover().config
    # Inserted: the cover's frame on the base top; grasped at the hub where the pads reach.
    assert abs(way["insert"]["p"][2] - 2 * c.base_half[2]) < 2e-4, way["insert"]
    assert np.linalg.norm(way["insert"]["p"][:2]) < c.clearance + 1e-4, way["insert"]
    assert abs(way["grasp"]["p"][2] - c.grasp_height) < 1.5e-3, way["grasp"]
    assert (task / "meshes" / "cover.stl").is_file() and (task / "meshes" / "base.stl").is_file()
