"""Geometry helpers shared by the scenes: part geoms with the tight-clearance contact settings."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import trimesh

from sim.scenes.base import PART_SOLIMP, PART_SOLREF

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
