"""What the scenes share: the tight-clearance contact settings, part geoms and meshes, frame
helpers. Imports no other scene module (`base` and `clutter` import it).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import trimesh

from skills.robot import Pose

# Contact parameters for tight-clearance parts: stiff, hard, no margin. MuJoCo's default
# solref 0.02 gave 160 um of impact penetration and 40-140 um of vibration at 20 um clearance;
# these give 4-18 um peak, <= 1 um at rest. Since MuJoCo 3.9 a margin inflates the geometry
# and eats the clearance.
PART_SOLREF = (0.002, 1.0)
PART_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)

BOX = mujoco.mjtGeom.mjGEOM_BOX
CYLINDER = mujoco.mjtGeom.mjGEOM_CYLINDER
ELLIPSOID = mujoco.mjtGeom.mjGEOM_ELLIPSOID


def add_part_geom(
    body: mujoco.MjsBody,
    name: str,
    kind: mujoco.mjtGeom,
    size: Sequence[float],
    pos: Sequence[float],
    rgba: Sequence[float],
    *,
    quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    contype: int = 1,
    conaffinity: int = 1,
    friction: float = 0.6,
    mass: float | None = None,
    density: float = 1000.0,
    group: int = 0,
) -> mujoco.MjsGeom:
    """A geom with the tight-clearance part contact settings (solref 0.002 1, margin = gap = 0)."""
    geom = body.add_geom(
        name=name,
        type=kind,
        size=list(size) + [0.0] * (3 - len(size)),
        pos=list(pos),
        quat=list(quat),
        rgba=list(rgba),
        contype=contype,
        conaffinity=conaffinity,
        condim=3,
        friction=[friction, 0.005, 0.0001],
        solref=list(PART_SOLREF),
        solimp=list(PART_SOLIMP),
        margin=0.0,
        gap=0.0,
        group=group,
    )
    if mass is not None:
        geom.mass = mass
    else:
        geom.density = density
    return geom


def merged(parts: Sequence[trimesh.Trimesh]) -> trimesh.Trimesh:
    """One mesh of `parts` (`trimesh.util.concatenate`, whose stubs promise only a Geometry)."""
    mesh = trimesh.util.concatenate(list(parts))
    assert isinstance(mesh, trimesh.Trimesh)  # meshes in, a mesh out
    return mesh


def box_mesh(half: Sequence[float], pos: Sequence[float]) -> trimesh.Trimesh:
    """A box mesh with half sizes `half` centred at `pos`."""
    return trimesh.creation.box(
        extents=2 * np.asarray(half), transform=trimesh.transformations.translation_matrix(pos)
    )


def cylinder_mesh(radius: float, half_height: float, pos: Sequence[float]) -> trimesh.Trimesh:
    """A z-axis cylinder mesh centred at `pos`."""
    return trimesh.creation.cylinder(
        radius=radius,
        height=2 * half_height,
        sections=32,
        transform=trimesh.transformations.translation_matrix(pos),
    )


def tilt_between(a: Pose, b: Pose) -> float:
    """Angle (rad) between the z axes of two frames."""
    return float(np.arccos(np.clip(a.rotation[:, 2] @ b.rotation[:, 2], -1.0, 1.0)))


def yaw_quat(yaw: float) -> list[float]:
    """Quaternion (w, x, y, z) of a rotation by `yaw` about z."""
    return [float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2))]
