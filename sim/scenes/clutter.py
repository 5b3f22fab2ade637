"""Clutter for out-of-distribution variants: distractor boxes near the pick part, a surface mat.

Every scene has the options on its `SceneConfig` (`distractors`, `distractor_distance`,
`distractor_rgba`, `mat_rgba`); `sim/cell.py` calls `add_clutter` after the scene's own
`build`, and `Scene.reset` calls `place_distractors` after placing the pick part. The
distractors are free boxes of three heights that land at seeded bearings around the pick part
each reset, so the segmenter sees other saturated objects beside it; the mat is a thin box of
another colour under the pick region (and under the pick part: `Scene.pick_rest_height`), so
every image has a different surface. A variant picks colours outside its task's part hues.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from sim.scenes.parts import BOX, add_part_geom, yaw_quat

if TYPE_CHECKING:
    from sim.scenes.base import Scene  # the type only: base imports this module

# Half sizes of the three distractor boxes (m): as tall as a brick to a salt box's neighbour.
DISTRACTOR_HALF = ((0.012, 0.009, 0.012), (0.012, 0.009, 0.016), (0.012, 0.009, 0.020))
DISTRACTOR_MASS = 0.02  # kg each
MAT_MARGIN = 0.06  # m the mat reaches beyond the pick region on every side
MAT_FRICTION = 0.8
MAT_THICKNESS = 0.001  # m; the pick part rests on the mat (`Scene.pick_rest_height`)


def distractor_names(count: int) -> tuple[str, ...]:
    """Body names of the first `count` distractors."""
    return tuple(f"distractor{k}" for k in range(count))


def add_clutter(scene: Scene, spec: mujoco.MjSpec) -> None:
    """Add the scene's mat and distractor bodies (after its own objects) to `spec.worldbody`."""
    c = scene.config
    if c.mat_rgba is not None:
        cx, cy = (sum(r) / 2 for r in (c.region_x, c.region_y))
        half = tuple((r[1] - r[0]) / 2 + MAT_MARGIN for r in (c.region_x, c.region_y))
        add_part_geom(
            spec.worldbody,
            "mat",
            BOX,
            (*half, MAT_THICKNESS / 2),
            (cx, cy, MAT_THICKNESS / 2),
            c.mat_rgba,
            friction=MAT_FRICTION,
        )
    if not c.distractors:
        return
    fx, fy, _ = c.fixture_pose
    z0 = scene.pick_rest_height()
    for k, name in enumerate(distractor_names(c.distractors)):
        body = spec.worldbody.add_body(name=name, pos=[fx, fy - 0.1 * (k + 1), z0])
        body.add_freejoint(name=f"{name}_free")
        half = DISTRACTOR_HALF[k]
        rgba = c.distractor_rgba[k]
        add_part_geom(body, name, BOX, half, (0, 0, half[2]), rgba, mass=DISTRACTOR_MASS)


def place_distractors(
    scene: Scene, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator
) -> None:
    """Put the distractors around the pick part (already placed): evenly spread bearings from a
    seeded start, each jittered by up to 0.3 rad, at seeded distances and yaws."""
    c = scene.config
    if not c.distractors:
        return
    joint = model.joint(f"{scene.pick_object}_free")
    centre = data.qpos[joint.qposadr[0] : joint.qposadr[0] + 2].copy()
    start = rng.uniform(0.0, 2 * math.pi)
    for k, name in enumerate(distractor_names(c.distractors)):
        bearing = start + 2 * math.pi * k / c.distractors + rng.uniform(-0.3, 0.3)
        r = rng.uniform(*c.distractor_distance)
        p = np.r_[
            centre + r * np.array([math.cos(bearing), math.sin(bearing)]), scene.pick_rest_height()
        ]
        j = model.joint(f"{name}_free")
        a, v = j.qposadr[0], j.dofadr[0]
        data.qpos[a : a + 3] = p
        data.qpos[a + 3 : a + 7] = yaw_quat(rng.uniform(-math.pi, math.pi))
        data.qvel[v : v + 6] = 0.0
