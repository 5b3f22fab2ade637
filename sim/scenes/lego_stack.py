"""LEGO 2x4 stacking: pick a red brick and press it onto a blue brick fixed on a green plate.

Real LEGO dimensions (8 mm pitch, 9.6 mm body, 4.8 x 1.7 mm studs, 0.1 mm play per side,
three 6.51 mm tubes), built from primitives after dm_control's Duplo model: a solid body box
carries brick-on-brick, table and finger contacts; studs collide only with the other brick's
tubes and walls (contype/conaffinity channels), so studs pass into the brick above.
Clutch comes from radial interference between studs and tubes: the tube radius is grown by
`interference` so each stud overlaps its tubes by that much when seated. The top 0.5 mm of
each stud is a flat half-ellipsoid dome (vertical tangent where it meets the shaft): a lead-in
that centres the tubes onto the studs. With flat cylinder tops the tube rims caught the stud
edges and the press force was erratic (11-22 N); a narrower tip cylinder only moved the step.

Measured in the standalone world (friction 0.3, upward force ramp 5 N/s until the brick rises
1 mm; `tests/sim/scenes/test_scene_objects.py`): separation 1.4 / 1.7 / 2.4 / 3.3 / 4.8 N at
5 / 10 / 20 / 30 / 50 um interference (about 1.2 N + 0.07 N per um), documented range
1.5-3.5 N at the default 20 um; pressing a brick resting on the studs home takes 3-9 N at
10-40 um. The brick weighs 0.023 N. Friction 0.5 made the press jam, hence 0.3. Pressed
through the fingers (scripted routine, 10 seeds each) 15 N seats 10/10 at 20, 30 and 40 um
and 3/10 at 50 um (the brick tilts in the grasp); 10 N seats 60/60 at 20 um, 7/10 at 30 um.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import trimesh

from sim.scene_configs import LegoStackConfig
from sim.scenes.base import PlacementCheck, Scene
from sim.scenes.parts import (
    BOX,
    CYLINDER,
    ELLIPSOID,
    add_part_geom,
    box_mesh,
    cylinder_mesh,
    merged,
    tilt_between,
    yaw_quat,
)
from skills.robot import Pose

PITCH = 0.008
PLAY = 0.0001  # per side: a 2x4 brick is 31.8 x 15.8 mm
LENGTH = 4 * PITCH - 2 * PLAY
WIDTH = 2 * PITCH - 2 * PLAY
HEIGHT = 0.0096
TOP = 0.001  # top plate thickness
WALL = 0.0012
STUD_R = 0.0024
STUD_H = 0.0017
LEAD_H = 0.0005  # stud tip: a flat half-ellipsoid dome that guides the tubes onto the stud
PLATE = (0.024, 0.024, 0.0016)  # base plate half sizes
STUDS = [(PITCH * (i - 1.5), PITCH * (j - 0.5)) for i in range(4) for j in range(2)]
TUBES = [(PITCH * (i - 1), 0.0) for i in range(3)]
# The 2x2 variant of the pick brick (a real 2x2: one tube) seats on the base's middle studs.
STUDS_2X2 = [(PITCH * (i - 0.5), PITCH * (j - 0.5)) for i in range(2) for j in range(2)]
TUBES_2X2 = [(0.0, 0.0)]
LENGTH_2X2 = 2 * PITCH - 2 * PLAY

# Collision channels: bit 1 world/fingers, bit 2 brick bodies, bit 8 studs against tubes/walls.
BODY_CHANNEL = (3, 3)
STUD_CHANNEL = (8, 0)
SOCKET_CHANNEL = (0, 8)


def tube_radius(interference: float) -> float:
    """Outer tube radius that overlaps each neighbouring stud by `interference`."""
    return math.hypot(PITCH / 2, PITCH / 2) - STUD_R + interference


class LegoStack(Scene):
    """Stack a 2x4 brick onto a 2x4 brick fixed on a base plate."""

    name = "lego_stack"
    config_type = LegoStackConfig
    pick_object = "brick"
    target_object = "base_brick"
    config: LegoStackConfig

    @property
    def yaw_symmetry(self) -> float:
        """A 2x4 looks the same after a half turn, a 2x2 after a quarter turn."""
        return math.pi / 2 if self.config.brick_size == "2x2" else math.pi

    @property
    def task_objects(self) -> tuple[str, ...]:
        return ("brick", "base_brick", "base_plate")

    @property
    def brick_layout(self) -> tuple[float, list[tuple[float, float]], list[tuple[float, float]]]:
        """(length, studs, tubes) of the pick brick; the base brick is always a 2x4."""
        if self.config.brick_size == "2x2":
            return LENGTH_2X2, STUDS_2X2, TUBES_2X2
        return LENGTH, STUDS, TUBES

    def build(self, spec: mujoco.MjSpec) -> None:
        c = self.config
        bx, by, byaw = c.base_pose
        plate = spec.worldbody.add_body(name="base_plate", pos=[bx, by, 0.0], quat=yaw_quat(byaw))
        add_part_geom(
            plate, "base_plate", BOX, PLATE, (0, 0, PLATE[2]), c.plate_rgba, friction=c.friction
        )
        base = spec.worldbody.add_body(
            name="base_brick", pos=[bx, by, 2 * PLATE[2]], quat=yaw_quat(byaw)
        )
        self._add_brick(base, "base_brick", c.base_rgba, (LENGTH, STUDS, TUBES))
        for k, (x, y) in enumerate(STUDS):
            base.add_site(name=f"base_brick_stud{k}", pos=[x, y, HEIGHT + STUD_H], size=[5e-4])
        fx, fy, fyaw = c.fixture_pose
        brick = spec.worldbody.add_body(name="brick", pos=[fx, fy, 0.0], quat=yaw_quat(fyaw))
        brick.add_freejoint(name="brick_free")
        self._add_brick(brick, "brick", c.brick_rgba, self.brick_layout)
        for k, (x, y) in enumerate(self.brick_layout[1]):
            brick.add_site(name=f"brick_hole{k}", pos=[x, y, STUD_H], size=[5e-4])

    def _add_brick(
        self,
        body: mujoco.MjsBody,
        prefix: str,
        rgba: tuple[float, ...],
        layout: tuple[float, list[tuple[float, float]], list[tuple[float, float]]],
    ) -> None:
        c = self.config
        f = c.friction
        length, studs, tubes = layout
        stud_mass = 0.02 * c.brick_mass / len(studs)
        add_part_geom(
            body,
            f"{prefix}_body",
            BOX,
            (length / 2, WIDTH / 2, HEIGHT / 2),
            (0, 0, HEIGHT / 2),
            rgba,
            contype=BODY_CHANNEL[0],
            conaffinity=BODY_CHANNEL[1],
            friction=f,
            mass=0.98 * c.brick_mass,
        )
        for k, (x, y) in enumerate(studs):
            shaft = (STUD_H - LEAD_H) / 2
            add_part_geom(
                body,
                f"{prefix}_stud{k}",
                CYLINDER,
                (STUD_R, shaft),
                (x, y, HEIGHT + shaft),
                rgba,
                contype=STUD_CHANNEL[0],
                conaffinity=STUD_CHANNEL[1],
                friction=f,
                mass=stud_mass,
            )
            add_part_geom(
                body,
                f"{prefix}_stud{k}_tip",
                ELLIPSOID,
                (STUD_R, STUD_R, LEAD_H),
                (x, y, HEIGHT + STUD_H - LEAD_H),
                rgba,
                contype=STUD_CHANNEL[0],
                conaffinity=STUD_CHANNEL[1],
                friction=f,
                mass=0.0,
            )
        hz = (HEIGHT - TOP) / 2
        sockets = [
            ((length / 2, WALL / 2, hz), (0, WIDTH / 2 - WALL / 2, hz)),
            ((length / 2, WALL / 2, hz), (0, -WIDTH / 2 + WALL / 2, hz)),
            ((WALL / 2, WIDTH / 2 - WALL, hz), (length / 2 - WALL / 2, 0, hz)),
            ((WALL / 2, WIDTH / 2 - WALL, hz), (-length / 2 + WALL / 2, 0, hz)),
        ]
        for k, (half, pos) in enumerate(sockets):
            add_part_geom(
                body,
                f"{prefix}_wall{k}",
                BOX,
                half,
                pos,
                rgba,
                contype=SOCKET_CHANNEL[0],
                conaffinity=SOCKET_CHANNEL[1],
                friction=f,
                mass=0.0,
                group=3,
            )
        r = tube_radius(c.interference)
        for k, (x, y) in enumerate(tubes):
            add_part_geom(
                body,
                f"{prefix}_tube{k}",
                CYLINDER,
                (r, hz),
                (x, y, hz),
                rgba,
                contype=SOCKET_CHANNEL[0],
                conaffinity=SOCKET_CHANNEL[1],
                friction=f,
                mass=0.0,
                group=3,
            )

    def goal_pose(self, model: mujoco.MjModel, data: mujoco.MjData) -> Pose:
        base = self.object_pose(model, data, "base_brick")
        return Pose(base.apply(np.array([0.0, 0.0, HEIGHT])), base.q)

    @property
    def insertion_depth(self) -> float:
        return STUD_H

    def grasp_pose(self) -> Pose:
        return Pose((0.0, 0.0, self.config.grasp_height), (0.0, 1.0, 0.0, 0.0))

    def outcome(self, model: mujoco.MjModel, data: mujoco.MjData) -> PlacementCheck:
        c = self.config
        brick = self.object_pose(model, data, "brick")
        goal = self.goal_pose(model, data)
        n = len(self.brick_layout[1])
        holes = np.array([data.site(f"brick_hole{k}").xpos for k in range(n)])
        # The studs under a centred brick: all 8 for a 2x4, the middle 4 for a 2x2.
        under = [k for k, (x, _y) in enumerate(STUDS) if abs(x) < self.brick_layout[0] / 2]
        studs = np.array([data.site(f"base_brick_stud{k}").xpos for k in under])
        # Every hole on one of those studs, whichever symmetric turn the brick took (a 2x4
        # grid meets the 8 studs only unturned or half-turned; a shifted brick leaves a
        # hole a pitch away from all of them).
        gaps = np.linalg.norm(holes[:, None, :] - studs[None, :, :], axis=2)
        click = float(np.max(np.min(gaps, axis=1)))
        gap = float(goal.inv().apply(brick.p)[2])
        xy = float(np.linalg.norm((brick.p - goal.p)[:2]))
        yaw = self.yaw_error(brick, goal)
        tilt = tilt_between(brick, goal)
        success = bool(click < c.click_tol and gap < c.seat_tol)
        on_top = xy < PITCH / 2 and yaw < 0.25 and -c.seat_tol < gap < STUD_H + 0.001
        return PlacementCheck(
            success=success,
            partial=bool(on_top and not success),
            depth_residual=max(gap, 0.0),
            xy_error=xy,
            yaw_error=yaw,
            tilt=tilt,
        )

    def object_mesh(self, name: str) -> trimesh.Trimesh:
        """The outer shape: body box and full-height cylindrical studs.

        The studs' 0.5 mm domes and the hidden tubes and walls are left out: they are below what
        a pose estimator resolves and invisible from outside.
        """
        if name == "base_plate":
            return box_mesh(PLATE, (0, 0, PLATE[2]))
        if name not in ("brick", "base_brick"):
            raise KeyError(f"lego_stack has no object {name!r}; objects: {self.objects}")
        length, studs, _tubes = self.brick_layout if name == "brick" else (LENGTH, STUDS, TUBES)
        parts = [box_mesh((length / 2, WIDTH / 2, HEIGHT / 2), (0, 0, HEIGHT / 2))]
        parts += [cylinder_mesh(STUD_R, STUD_H / 2, (x, y, HEIGHT + STUD_H / 2)) for x, y in studs]
        return merged(parts)
