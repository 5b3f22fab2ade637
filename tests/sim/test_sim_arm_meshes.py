"""The Panda's meshes on the simulated FR3 (sim/arm_meshes.py) change its shapes and nothing
else: the same kinematics (pinocchio to 1e-9), inertias, fingers and wrist images; the links
touch the table and each other through their meshes; without the package, the capsules and
one line saying so; the converted meshes are kept on disk for the next process."""

from __future__ import annotations

from collections.abc import Iterator
from itertools import chain
from pathlib import Path

import mujoco
import numpy as np
import pytest

from sim import arm_meshes
from sim.cell import build_model, build_spec, capsule_extent
from sim.kinematics import Fr3Kinematics
from sim.scenes import SCENES, make_scene
from sim.scripted import ScriptedConfig, ScriptedInsertion
from sim.sim_robot import SimRobot, SimRobotConfig

FINGERS = ("left_finger", "right_finger")
BODIES = [*arm_meshes.LINKS, "hand", *FINGERS]

pytestmark = pytest.mark.skipif(
    arm_meshes.mesh_dir() is None, reason="the sim extra (example-robot-data) is not installed"
)


@pytest.fixture(scope="module")
def models() -> tuple[mujoco.MjModel, mujoco.MjModel]:
    """(capsule arm, mesh arm) of the bare cell."""
    return build_model(meshes=False), build_model(meshes=True)


def test_only_the_shapes_change(models: tuple[mujoco.MjModel, mujoco.MjModel]) -> None:
    old, new = models
    for body in BODIES:
        a, b = old.body(body), new.body(body)
        for field in ("pos", "quat", "mass", "inertia", "ipos", "iquat"):
            np.testing.assert_array_equal(getattr(b, field), getattr(a, field), err_msg=body)
    for field in ("jnt_range", "dof_damping", "dof_armature", "actuator_forcerange"):
        np.testing.assert_array_equal(getattr(new, field), getattr(old, field), err_msg=field)
    for finger in FINGERS:  # the boxes the grasps were tuned on and the policies saw
        for a, b in zip(
            _geoms(old, finger, contype=2), _geoms(new, finger, contype=2), strict=True
        ):
            for field in ("size", "pos", "friction", "solref", "condim", "rgba", "group"):
                np.testing.assert_array_equal(getattr(b, field), getattr(a, field))
    for link in arm_meshes.LINKS:  # meshes collide with what the capsules did, and each other
        (collision,) = _geoms(new, link, contype=2 | arm_meshes.SELF)
        assert collision.type == mujoco.mjtGeom.mjGEOM_MESH
        assert collision.conaffinity == 1 | arm_meshes.SELF
        drawn = _geoms(new, link, contype=0)
        assert drawn and all(g.group == arm_meshes.VISIBLE for g in drawn)


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_the_cameras_clip_planes_stay(scene: str) -> None:
    """znear and zfar are fractions of the extent: the capsule arm's, whatever the scene."""
    assert build_model(make_scene(scene), meshes=True).stat.extent == capsule_extent()
    assert build_model(make_scene(scene), meshes=False).stat.extent == capsule_extent()


def test_the_wrist_camera_sees_what_the_policies_were_trained_on() -> None:
    """At the critical segment's start (held brick over the base brick) the wrist frame of the
    mesh arm is the capsule arm's to the bit, colour and depth: the fingers kept their look and
    no link or hand mesh is in view."""
    old = SimRobot(make_scene("lego_stack"), seed=1, config=SimRobotConfig(arm_meshes=False))
    new = SimRobot(make_scene("lego_stack"), seed=1, config=SimRobotConfig(arm_meshes=True))
    try:
        script = ScriptedInsertion(old, old.ground_truth, ScriptedConfig())
        for _ in chain(script.pick(), script.to_segment_start()):
            pass
        a = old.capture("wrist")
        new.data.qpos[:], new.data.act[:] = old.data.qpos, old.data.act  # what a camera sees
        mujoco.mj_forward(new.model, new.data)
        b = new._cameras.capture(new.data, "wrist")  # the state as set, without a control sync
        np.testing.assert_array_equal(b.rgb, a.rgb)
        np.testing.assert_array_equal(b.depth, a.depth)
    finally:
        old.close()
        new.close()


def test_fk_matches_pinocchio(models: tuple[mujoco.MjModel, mujoco.MjModel]) -> None:
    _, m = models
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    for frame in ("tcp", "flange"):
        kin = Fr3Kinematics(frame)
        for _ in range(5):
            q = rng.uniform(m.jnt_range[:7, 0], m.jnt_range[:7, 1])
            d.qpos[:7], d.qpos[7:9] = q, 0.02
            mujoco.mj_kinematics(m, d)
            pose = kin.pose(q, finger_width=0.04)
            np.testing.assert_allclose(pose.p, d.site(frame).xpos, atol=1e-9)
            np.testing.assert_allclose(pose.rotation.ravel(), d.site(frame).xmat, atol=1e-9)


@pytest.mark.parametrize("link", ["link5", "link7", "hand"])
def test_a_link_meets_the_table_at_its_mesh(link: str) -> None:
    """The arm reaching over the table, the table top raised to the lowest point of the link's
    collision mesh: a contact with that mesh once the top is 1 mm above it, none 1 mm below (a
    capsule would meet it at another height)."""
    q = [0.0, 0.6, 0.0, -1.2, 0.0, 1.9, 0.785]
    m = build_model(meshes=True)
    d = mujoco.MjData(m)
    d.qpos[:7] = q
    mujoco.mj_kinematics(m, d)
    (geom,) = _geoms(m, link, contype=2 | arm_meshes.SELF)
    mesh = m.mesh(int(geom.dataid[0]))
    verts = m.mesh_vert[mesh.vertadr[0] : mesh.vertadr[0] + mesh.vertnum[0]]
    corners = d.geom(geom.id).xpos + verts @ d.geom(geom.id).xmat.reshape(3, 3).T
    low = corners[corners[:, 2].argmin()]
    for gap, touches in ((-0.001, False), (0.001, True)):
        spec = build_spec(
            meshes=True
        )  # the table is static: it moves in the spec, before compiling
        table = spec.geom("table_top")
        assert np.all(np.abs(low[:2] - table.pos[:2]) < table.size[:2]), "not over the table"
        table.pos[2] = low[2] + gap - table.size[2]
        m = spec.compile()
        d = mujoco.MjData(m)
        d.qpos[:7] = q
        mujoco.mj_forward(m, d)
        pair = {m.geom(geom.name).id, m.geom("table_top").id}
        hits = [c for c in d.contact[: d.ncon] if {c.geom1, c.geom2} == pair]
        assert bool(hits) == touches, (link, gap)
        if touches:
            assert min(c.dist for c in hits) == pytest.approx(-gap, abs=2e-4)
            assert min(np.linalg.norm(c.pos[:2] - low[:2]) for c in hits) < 0.03


def test_the_links_collide_with_each_other_not_the_fingers() -> None:
    """Folded onto itself, the hand and link7 meet links 1 and 2 (the capsule arm passed
    through itself); at home and reaching, no link touches another; fingers are not in it."""
    m = build_model(meshes=True)
    d = mujoco.MjData(m)
    pairs = {}
    for name, q in {
        "home": [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785],
        "reach": [0.0, 0.6, 0.0, -1.2, 0.0, 1.9, 0.785],
        "folded": [0.0, 0.0, 0.0, -3.0, 0.0, 0.6, 0.0],
    }.items():
        d.qpos[:7], d.qpos[7:9] = q, 0.0  # fingers closed: pad on pad
        mujoco.mj_forward(m, d)
        robot = m.geom_contype & (2 | arm_meshes.SELF) > 0
        pairs[name] = {
            tuple(sorted((m.geom(c.geom1).name, m.geom(c.geom2).name)))
            for c in d.contact[: d.ncon]
            if robot[c.geom1] and robot[c.geom2]
        }
    assert pairs["home"] == pairs["reach"] == set()
    assert {("hand_collision", "link1_collision"), ("link1_collision", "link7_collision")} <= (
        pairs["folded"]
    )
    assert all(a.endswith("_collision") and b.endswith("_collision") for a, b in pairs["folded"])


def test_without_the_package_the_capsules_and_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(arm_meshes, "DISTRIBUTION", "example-robot-data-not-here")
    arm_meshes.mesh_dir.cache_clear()
    try:
        m = build_model(meshes=True)
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "example-robot-data-not-here not installed" in err[0]
        assert "pip install 'crux[sim]'" in err[0]
        assert mujoco.mjtGeom.mjGEOM_MESH not in m.geom_type
        assert m.ngeom == build_model(meshes=False).ngeom
    finally:
        arm_meshes.mesh_dir.cache_clear()


def _geoms(m: mujoco.MjModel, body: str, contype: int) -> list:
    """The body's geoms of one contact type, in model order."""
    bid = m.body(body).id
    return [
        m.geom(i)
        for i in range(m.ngeom)
        if m.geom_bodyid[i] == bid and m.geom_contype[i] == contype
    ]


@pytest.fixture
def cache_home(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Iterator[Path]:
    """An empty disk cache of the converted meshes; the process's own cache cleared around."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    arm_meshes.visual_parts.cache_clear()
    yield tmp_path
    arm_meshes.visual_parts.cache_clear()


def test_the_converted_meshes_are_kept_on_disk_and_read_back(
    cache_home: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The first process converts and writes the cache; a later one reads the same parts
    from it without converting."""
    parts = arm_meshes.visual_parts("link3")
    kept = arm_meshes.cache_folder() / "link3.npz"
    assert kept.is_file() and kept.is_relative_to(cache_home)
    assert [p.name for p in kept.parent.iterdir()] == ["link3.npz"]  # no temporary file left
    arm_meshes.visual_parts.cache_clear()

    def no_conversion(name: str) -> None:
        raise AssertionError(f"{name} converted again")

    monkeypatch.setattr(arm_meshes, "_convert", no_conversion)
    assert arm_meshes.visual_parts("link3") == parts


def test_a_damaged_cache_file_is_converted_again(cache_home: Path) -> None:
    parts = arm_meshes.visual_parts("link5")
    kept = arm_meshes.cache_folder() / "link5.npz"
    kept.write_bytes(kept.read_bytes()[:1000])  # a file cut short
    arm_meshes.visual_parts.cache_clear()
    assert arm_meshes.visual_parts("link5") == parts
    arm_meshes.visual_parts.cache_clear()
    with np.load(kept, allow_pickle=False) as saved:  # rewritten whole
        assert len(saved["rgba"]) == len(parts)


def test_an_unwritable_cache_costs_only_the_conversion(
    cache_home: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    blocked = cache_home / "not-a-folder"
    blocked.write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocked))
    parts = arm_meshes.visual_parts("link2")
    assert parts and all(len(p.stl) > 84 for p in parts)
    err = capsys.readouterr().err
    assert "could not keep the arm meshes in" in err and "not-a-folder" in err
    assert [p.name for p in cache_home.iterdir()] == ["not-a-folder"]
