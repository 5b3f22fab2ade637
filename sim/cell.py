"""Composes the simulated work cell: robot, table, lights, cameras, then a scene's objects.

World frame = robot base frame. The table top is the plane z = 0 and covers at least
x in [0.25, 0.85], y in [-0.4, 0.4]; the robot base stands on a pedestal at the origin, at
table height. Physics options (1 ms, implicitfast, elliptic cone, impratio 10, noslip 3, no
shadows) were chosen for tight-clearance insertion by measurements on this machine kind:
stiff contacts need a solref of at least 2 steps, the discrete integrator jammed more, the
elliptic cone slips less, noslip 3 cut in-hand slip from 0.9-1.4 mm to 0.002-0.05 mm for
10-25 % of speed, and a shadow map costs 26-57 ms per 224x224 CPU render (2.4 ms without).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from sim import arm_meshes, controller
from sim.looks import add_to_spec as add_looks
from sim.scenes.clutter import add_clutter

if TYPE_CHECKING:
    from sim.scenes.base import Scene

FR3_XML = Path(__file__).parent / "assets" / "fr3.xml"

TIMESTEP = 0.001
TABLE_CENTRE = (0.55, 0.0)
TABLE_HALF = (0.35, 0.5, 0.02)  # x, y half extents and half thickness, m
FLOOR_Z = -0.75
# Contact parameters for static fixtures (table, pedestal): stiff (MuJoCo's default solref
# 0.02 let parts sink 160 um into what they hit).
FIXTURE_SOLREF = (0.004, 1.0)
FIXTURE_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)


@dataclass(frozen=True)
class CameraConfig:
    """A pinhole camera: resolution in pixels and vertical field of view in degrees."""

    width: int = 224
    height: int = 224
    fovy: float = 58.0


# D405-like: the sensor's 58 deg vertical field of view, a square 224x224 crop; mounted on the
# hand beside the fingers, looking along the approach axis, tilted to see the finger tips.
WRIST_POS = (0.07, 0.0, 0.045)  # hand frame, m
WRIST_LOOK_AT = (0.0, 0.0, 0.25)  # hand frame, m: a point 0.15 m beyond the TCP
OVERVIEW_POS = (1.5, 0.0, 1.0)
OVERVIEW_LOOK_AT = (0.35, 0.0, 0.1)


def look_at_quat(pos: NDArray, target: NDArray, right_hint: NDArray | None = None) -> NDArray:
    """MuJoCo camera quaternion (camera looks along -z, image up is +y) aimed at `target`.

    `right_hint` fixes the image's right direction (projected orthogonal to the view axis);
    by default the image is kept upright with respect to world z.
    """
    forward = np.asarray(target, float) - np.asarray(pos, float)
    forward /= np.linalg.norm(forward)
    z = -forward
    x = np.cross(forward, [0.0, 0.0, 1.0]) if right_hint is None else np.asarray(right_hint, float)
    x = x - z * (x @ z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([x, y, z]).ravel())
    return quat


def _box(body: mujoco.MjsBody, name: str, half: tuple, pos: tuple, rgba: tuple) -> None:
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(half),
        pos=list(pos),
        rgba=list(rgba),
        solref=list(FIXTURE_SOLREF),
        solimp=list(FIXTURE_SOLIMP),
        friction=[0.8, 0.005, 0.0001],
    )


def build_spec(
    scene: Scene | None = None,
    wrist: CameraConfig = CameraConfig(),
    overview: CameraConfig = CameraConfig(),
    meshes: bool = True,
) -> mujoco.MjSpec:
    """The cell as an MjSpec: the robot from `fr3.xml` (with `meshes`, the Panda's meshes on it
    where the `sim` extra is installed: `sim/arm_meshes.py`), fixtures, cameras, then `scene`."""
    spec = mujoco.MjSpec.from_file(str(FR3_XML))
    if meshes and arm_meshes.dress(spec):
        # The cameras' clip planes are fractions of the extent (vis.map.znear, zfar), which the
        # meshes enlarge: pinned to the capsule arm's, every depth pixel stays as it was.
        spec.stat.extent = capsule_extent()
    spec.modelname = "crux_cell" if scene is None else f"crux_{scene.name}"

    opt = spec.option
    opt.timestep = TIMESTEP
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.impratio = 10.0
    opt.noslip_iterations = 3

    vis = spec.visual
    vis.quality.shadowsize = 0
    vis.quality.offsamples = 0  # no MSAA: exact depth from the same pass, faster on the CPU
    vis.global_.offwidth = max(640, wrist.width, overview.width)
    vis.global_.offheight = max(480, wrist.height, overview.height)
    vis.headlight.ambient = [0.35, 0.35, 0.35]
    vis.headlight.diffuse = [0.4, 0.4, 0.4]
    vis.map.znear = 0.005  # fraction of the model extent: ~1 cm, below the D405's 7 cm

    world = spec.worldbody
    world.add_light(pos=[0.5, 0.0, 1.5], dir=[0.0, 0.0, -1.0], diffuse=[0.6, 0.6, 0.6])
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[3.0, 3.0, 0.1],
        pos=[0.0, 0.0, FLOOR_Z],
        rgba=[0.45, 0.47, 0.5, 1.0],
    )
    tx, ty = TABLE_CENTRE
    hx, hy, hz = TABLE_HALF
    _box(world, "table_top", (hx, hy, hz), (tx, ty, -hz), (0.72, 0.6, 0.45, 1.0))
    leg_h = (-2 * hz - FLOOR_Z) / 2
    for i, (sx, sy) in enumerate([(1, 1), (1, -1), (-1, 1), (-1, -1)]):
        pos = (tx + sx * (hx - 0.04), ty + sy * (hy - 0.04), FLOOR_Z + leg_h)
        _box(world, f"table_leg{i}", (0.025, 0.025, leg_h), pos, (0.4, 0.33, 0.25, 1.0))
    ped_h = -FLOOR_Z / 2
    _box(world, "pedestal", (0.13, 0.13, ped_h), (-0.04, 0.0, FLOOR_Z + ped_h), (0.3, 0.3, 0.32, 1))

    world.add_camera(
        name="overview",
        pos=list(OVERVIEW_POS),
        quat=list(look_at_quat(np.array(OVERVIEW_POS), np.array(OVERVIEW_LOOK_AT))),
        fovy=overview.fovy,
    )
    hand = spec.body("hand")
    hand.add_camera(
        name="wrist",
        pos=list(WRIST_POS),
        # image right = hand +y (the fingers' opening direction)
        quat=list(look_at_quat(np.array(WRIST_POS), np.array(WRIST_LOOK_AT), np.array([0, 1, 0]))),
        fovy=wrist.fovy,
    )

    controller.add_to_spec(spec)
    if scene is not None:
        scene.build(spec)
        add_clutter(scene, spec)
        add_looks(scene, spec)  # textures and lights a visual randomisation needs, if any
    return spec


@cache
def capsule_extent() -> float:
    """The cell's model extent with fr3.xml's capsules (no scene: none of them changes it)."""
    return float(build_spec(meshes=False).compile().stat.extent)


def build_model(
    scene: Scene | None = None,
    wrist: CameraConfig = CameraConfig(),
    overview: CameraConfig = CameraConfig(),
    meshes: bool = True,
) -> mujoco.MjModel:
    """Compile the cell (see `build_spec`)."""
    return build_spec(scene, wrist, overview, meshes).compile()
