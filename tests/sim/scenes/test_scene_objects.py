"""The scene objects alone on a table plane (no arm): clutch, outcomes, randomisation, meshes."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.scenes import LegoStack, PegInHole, make_scene
from sim.scenes.lego_stack import HEIGHT, LENGTH, PLATE, STUD_H, WIDTH
from sim.scenes.standalone import standalone_model


def _seated(interference: float = 20e-6) -> tuple[LegoStack, mujoco.MjModel, mujoco.MjData]:
    scene = LegoStack(interference=interference)
    model, data = standalone_model(scene)
    bx, by, _ = scene.config.base_pose
    scene.set_pick_pose(model, data, np.array([bx, by, 2 * PLATE[2] + HEIGHT]), 0.0)
    mujoco.mj_forward(model, data)
    for _ in range(300):
        mujoco.mj_step(model, data)
    return scene, model, data


def _lift_force_to_separate(model: mujoco.MjModel, data: mujoco.MjData, rate: float) -> float:
    """Ramp an upward force on the brick (N/s) until it rises 1 mm; return that force."""
    bid = model.body("brick").id
    z0 = data.body("brick").xpos[2]
    for i in range(int(10.0 / model.opt.timestep)):
        force = rate * i * model.opt.timestep
        data.xfrc_applied[bid, 2] = force
        mujoco.mj_step(model, data)
        if data.body("brick").xpos[2] - z0 > 1e-3:
            return force
    return float("inf")


def test_stacked_brick_holds_under_its_weight_and_twice_that_pull() -> None:
    scene, model, data = _seated()
    assert scene.outcome(model, data).success
    weight = scene.config.brick_mass * 9.81
    bid = model.body("brick").id
    # Upside-down equivalent: pull up with twice the brick's weight for one second.
    data.xfrc_applied[bid, 2] = 2 * weight
    z0 = data.body("brick").xpos[2]
    for _ in range(1000):
        mujoco.mj_step(model, data)
    assert abs(data.body("brick").xpos[2] - z0) < 1e-4
    assert scene.outcome(model, data).success


def test_brick_separates_in_the_documented_force_range() -> None:
    # Module docstring of sim/scenes/lego_stack.py: 1.5-3.5 N at the default 20 um.
    _, model, data = _seated()
    force = _lift_force_to_separate(model, data, rate=5.0)
    assert force > 1.5 and force < 3.5


def test_more_interference_needs_more_force_to_separate() -> None:
    forces = [_lift_force_to_separate(*_seated(i)[1:], rate=5.0) for i in (5e-6, 50e-6)]
    assert forces[1] > 1.5 * forces[0]


def test_brick_on_studs_is_partial_then_success_when_pressed() -> None:
    scene = LegoStack()
    model, data = standalone_model(scene)
    bx, by, _ = scene.config.base_pose
    top = 2 * PLATE[2] + HEIGHT
    scene.set_pick_pose(model, data, np.array([bx + 3e-4, by, top + STUD_H - 2e-4]), 0.01)
    mujoco.mj_forward(model, data)
    for _ in range(200):
        mujoco.mj_step(model, data)
    placed = scene.outcome(model, data)
    assert placed.partial and not placed.success
    assert placed.depth_residual > 1e-3
    bid = model.body("brick").id
    for i in range(4000):  # press with a force ramp up to 20 N
        data.xfrc_applied[bid, 2] = -5.0 * i * 1e-3
        mujoco.mj_step(model, data)
        if scene.outcome(model, data).success:
            break
    pressed = scene.outcome(model, data)
    assert pressed.success and not pressed.partial
    assert pressed.depth_residual < scene.config.seat_tol


def test_brick_rotated_half_a_turn_also_clicks() -> None:
    scene, model, data = _seated()
    bx, by, _ = scene.config.base_pose
    scene.set_pick_pose(model, data, np.array([bx, by, 2 * PLATE[2] + HEIGHT]), np.pi)
    mujoco.mj_forward(model, data)
    assert scene.outcome(model, data).success


def test_brick_on_the_table_is_neither_success_nor_partial() -> None:
    scene = LegoStack()
    model, data = standalone_model(scene)
    scene.reset(model, data, np.random.default_rng(0), fixture=True)
    mujoco.mj_forward(model, data)
    outcome = scene.outcome(model, data)
    assert not outcome.success and not outcome.partial


@pytest.mark.parametrize("chamfer", [0.0, 0.001])
def test_peg_outcomes_inserted_half_in_and_on_table(chamfer: float) -> None:
    scene = PegInHole(chamfer=chamfer)
    model, data = standalone_model(scene)
    hx, hy, _ = scene.config.hole_pose
    floor = scene.config.floor
    scene.set_pick_pose(model, data, np.array([hx, hy, floor]), 0.0)
    mujoco.mj_forward(model, data)
    for _ in range(300):
        mujoco.mj_step(model, data)
    inserted = scene.outcome(model, data)
    assert inserted.success and not inserted.partial
    # Half way in: partial.
    scene.set_pick_pose(model, data, np.array([hx, hy, floor + 0.012]), np.pi / 2)
    mujoco.mj_forward(model, data)
    half = scene.outcome(model, data)
    assert half.partial and not half.success
    assert half.depth_residual == pytest.approx(0.012, abs=1e-6)
    assert half.yaw_error == pytest.approx(0.0, abs=1e-9)  # square: a quarter turn looks the same
    scene.reset(model, data, np.random.default_rng(0), fixture=True)
    mujoco.mj_forward(model, data)
    away = scene.outcome(model, data)
    assert not away.success and not away.partial


def test_aligned_peg_falls_in_and_a_displaced_one_hits_the_wall() -> None:
    for clearance in (5e-5, 1e-4):
        scene = PegInHole(clearance=clearance)
        model, data = standalone_model(scene)
        hx, hy, _ = scene.config.hole_pose
        top = scene.config.floor + scene.config.hole_depth
        scene.set_pick_pose(model, data, np.array([hx, hy, top + 0.001]), 0.0)
        mujoco.mj_forward(model, data)
        for _ in range(600):
            mujoco.mj_step(model, data)
        assert scene.outcome(model, data).success
    # The hole is as wide as configured: a peg displaced by more than the clearance hits a wall.
    scene = PegInHole(clearance=1e-4)
    model, data = standalone_model(scene)
    hx, hy, _ = scene.config.hole_pose
    scene.set_pick_pose(model, data, np.array([hx + 3e-4, hy, scene.config.floor + 0.01]), 0.0)
    mujoco.mj_forward(model, data)
    assert data.ncon > 0 and np.min(data.contact.dist[: data.ncon]) < -1e-4


def test_chamfer_is_a_45_degree_bevel_at_the_rim() -> None:
    scene = PegInHole(chamfer=0.002, clearance=1e-4)
    model, data = standalone_model(scene)
    mujoco.mj_forward(model, data)
    c = scene.config
    hx, hy, _ = c.hole_pose
    a = c.peg_side / 2 + c.clearance
    top = c.floor + c.hole_depth
    geomid = np.zeros(1, np.int32)
    down = np.array([0.0, 0.0, -1.0])

    def surface_z(x: float, y: float) -> float:
        start = np.array([hx + x, hy + y, top + 0.01])
        dist = mujoco.mj_ray(model, data, start, down, None, 1, -1, geomid)
        return float(start[2] - dist)

    for frac in (0.25, 0.5, 0.75):  # across the bevel of the +x wall, and of the -y wall
        assert surface_z(a + frac * c.chamfer, 0.0) == pytest.approx(
            top - (1 - frac) * c.chamfer, abs=1e-6
        )
        assert surface_z(0.003, -a - frac * c.chamfer) == pytest.approx(
            top - (1 - frac) * c.chamfer, abs=1e-6
        )
    assert surface_z(a + 1.5 * c.chamfer, 0.0) == pytest.approx(top, abs=1e-9)
    assert surface_z(a - 1e-5, 0.0) == pytest.approx(c.floor, abs=1e-9)  # inside: the bottom


@pytest.mark.parametrize("name", ["lego_stack", "peg_in_hole"])
def test_seeded_randomisation_is_reproducible_and_fixture_is_fixed(name: str) -> None:
    scene = make_scene(name)
    model, data = standalone_model(scene)

    def pose(seed: int, fixture: bool) -> np.ndarray:
        mujoco.mj_resetData(model, data)
        scene.reset(model, data, np.random.default_rng(seed), fixture)
        mujoco.mj_forward(model, data)
        p = scene.object_pose(model, data, scene.pick_object)
        return np.r_[p.p, p.yaw]

    a, b, c = pose(1, False), pose(1, False), pose(2, False)
    np.testing.assert_array_equal(a, b)
    assert np.linalg.norm(a - c) > 1e-3
    cfg = scene.config
    for p in (a, c):
        assert cfg.region_x[0] <= p[0] <= cfg.region_x[1]
        assert cfg.region_y[0] <= p[1] <= cfg.region_y[1]
        assert cfg.region_yaw[0] <= p[3] <= cfg.region_yaw[1]
    f1, f2 = pose(1, True), pose(2, True)
    np.testing.assert_array_equal(f1, f2)
    np.testing.assert_allclose(f1[[0, 1, 3]], cfg.fixture_pose, atol=1e-12)


def test_meshes_have_the_objects_dimensions() -> None:
    brick = LegoStack().object_mesh("brick")
    np.testing.assert_allclose(brick.extents, [LENGTH, WIDTH, HEIGHT + STUD_H], atol=1e-9)
    np.testing.assert_allclose(brick.bounds[0, 2], 0.0, atol=1e-12)
    peg = PegInHole(peg_side=0.02, peg_length=0.06).object_mesh("peg")
    np.testing.assert_allclose(peg.extents, [0.02, 0.02, 0.06], atol=1e-12)
    assert peg.volume == pytest.approx(0.02 * 0.02 * 0.06, rel=1e-9)
    with pytest.raises(KeyError):
        PegInHole().object_mesh("brick")


def test_unknown_scene_and_bad_config_are_rejected() -> None:
    with pytest.raises(KeyError, match="unknown scene"):
        make_scene("jenga")
    with pytest.raises(ValueError):
        make_scene("peg_in_hole", clearance=-1e-4)
    with pytest.raises(ValueError):
        make_scene("lego_stack", no_such_option=1)
    with pytest.raises(ValueError, match="lower bound"):
        make_scene("lego_stack", region_x=(0.5, 0.4))
    with pytest.raises(ValueError, match="chamfer"):
        make_scene("peg_in_hole", chamfer=0.05)
