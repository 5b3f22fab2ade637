"""Fan cover: pick a cover by its hub, align its two holes over the base's studs, press it
until two spring-loaded hooks snap over its edges.

The base is fixed (the paper does not estimate it either, though the trees may). The cover is a
square plate with a square hub on top (where the fingers hold it); the plate is built from
five boxes around two square holes so that every contact is box-box. The base carries two
square studs and, at the cover's two edges along y, a hook each: a body on a slide joint
(moving outward) with a spring (`hook_stiffness`, preloaded by `hook_preload` against its
inner stop) and a catch: a box turned 45 degrees about x whose upper face is the lead-in ramp
and whose lower face holds the plate down once it has passed. A slide joint with a spring
is what MuJoCo does robustly here: the ramp contact is box-box, the spring force is linear in
the deflection (press force follows from it and the ramp angle), and the outcome reads the
hook positions directly; an equality that engages past a depth would snap without any force.
Armature on the joint keeps the hook's period (~27 ms) well above the 1 ms step; damping makes
it overdamped, so the snap does not slam the cover onto the base (see `hook_damping`).

Measured (`tests/sim/scenes/test_scene_fan_cover.py`): the cover rests on the ramps ~6 mm proud
with its holes on the studs (partial); a force ramp snaps it at ~16 N. Through the fingers a
30 N press (what 4000 N/m hooks needed) slid the cover ~1 mm up the hub; 15-20 N does not.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import trimesh

from sim.scene_configs import FanCoverConfig
from sim.scenes.base import PlacementCheck, Scene
from sim.scenes.parts import BOX, add_part_geom, box_mesh, merged, tilt_between, yaw_quat
from skills.robot import Pose

TURN45_X = (math.cos(math.pi / 8), math.sin(math.pi / 8), 0.0, 0.0)  # 45 degrees about x


class FanCover(Scene):
    """Press a cover onto a fixed base over two studs until two hooks snap."""

    name = "fan_cover"
    config_type = FanCoverConfig
    pick_object = "cover"
    target_object = "base"
    yaw_symmetry = math.pi
    config: FanCoverConfig

    def _hole(self) -> float:
        c = self.config
        return c.stud_half + c.clearance

    def _plate_boxes(self) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
        """(half sizes, centre) of the plate around the two holes, then the hub (cover frame)."""
        c = self.config
        L, a, t = c.cover_half, self._hole(), c.plate / 2
        band = (L - a) / 2  # half width of the strips beyond the holes' band
        inner = c.stud_x - a
        outer = (L - c.stud_x - a) / 2
        return [
            ((L, band, t), (0.0, a + band, t)),
            ((L, band, t), (0.0, -a - band, t)),
            ((inner, a, t), (0.0, 0.0, t)),
            ((outer, a, t), (c.stud_x + a + outer, 0.0, t)),
            ((outer, a, t), (-c.stud_x - a - outer, 0.0, t)),
            ((c.hub_half, c.hub_half, c.hub_height / 2), (0.0, 0.0, c.plate + c.hub_height / 2)),
        ]

    def _base_top(self) -> float:
        return 2 * self.config.base_half[2]

    def build(self, spec: mujoco.MjSpec) -> None:
        c = self.config
        bx, by, byaw = c.base_pose
        base = spec.worldbody.add_body(name="base", pos=[bx, by, 0.0], quat=yaw_quat(byaw))
        top = self._base_top()
        hx, hy, hz = c.base_half
        f = c.friction
        add_part_geom(base, "base_block", BOX, (hx, hy, hz), (0, 0, hz), c.base_rgba, friction=f)
        s, h = c.stud_half, c.stud_height / 2
        for k, sign in enumerate((1.0, -1.0)):
            pos = (sign * c.stud_x, 0.0, top + h)
            add_part_geom(base, f"base_stud{k}", BOX, (s, s, h), pos, c.base_rgba, friction=f)
        # Hooks at the plate's +y and -y edges; hook frame: on the post's inner face, at the
        # base top, y pointing outward (the slide axis).
        post = c.cover_half + c.hook_gap
        post_h = (c.plate + 2 * c.catch) / 2  # top = the ramp's top edge: no ledge over the plate
        d = c.catch / math.sqrt(2)  # half side of the catch's square cross-section
        for k, sign in enumerate((1.0, -1.0)):
            hook = base.add_body(
                name=f"hook{k}",
                pos=[0.0, sign * post, top],
                quat=yaw_quat(0.0 if sign > 0 else math.pi),
            )
            hook.add_joint(
                name=f"hook{k}_slide",
                type=mujoco.mjtJoint.mjJNT_SLIDE,
                axis=[0.0, 1.0, 0.0],
                range=[0.0, 0.004],
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                stiffness=c.hook_stiffness,
                springref=-c.hook_preload,
                damping=c.hook_damping,
                armature=0.05,
                solref_limit=[0.004, 1.0],
            )
            spec.add_exclude(bodyname1="base", bodyname2=f"hook{k}")  # the post stands on it
            add_part_geom(
                hook,
                f"hook{k}_post",
                BOX,
                (0.01, 0.0015, post_h),
                (0, 0.0015, post_h),
                c.base_rgba,
                friction=f,
                mass=0.004,
            )
            add_part_geom(
                hook,
                f"hook{k}_catch",
                BOX,
                (0.01, d, d),
                (0.0, 0.0, c.plate + c.catch),
                c.base_rgba,
                quat=TURN45_X,
                friction=f,
                mass=0.001,
            )
        fx, fy, fyaw = c.fixture_pose
        z0 = self.pick_rest_height()
        cover = spec.worldbody.add_body(name="cover", pos=[fx, fy, z0], quat=yaw_quat(fyaw))
        cover.add_freejoint(name="cover_free")
        boxes = self._plate_boxes()
        volume = sum(8 * np.prod(half) for half, _ in boxes)
        for k, (half, pos) in enumerate(boxes):
            add_part_geom(
                cover,
                f"cover_box{k}",
                BOX,
                half,
                pos,
                c.cover_rgba,
                friction=f,
                mass=c.cover_mass * 8 * float(np.prod(half)) / volume,
            )

    def goal_pose(self, model: mujoco.MjModel, data: mujoco.MjData) -> Pose:
        base = self.object_pose(model, data, "base")
        return Pose(base.apply(np.array([0.0, 0.0, self._base_top()])), base.q)

    @property
    def insertion_depth(self) -> float:
        return self.config.stud_height

    def grasp_pose(self) -> Pose:
        return Pose((0.0, 0.0, self.config.grasp_height), (0.0, 1.0, 0.0, 0.0))

    def hook_deflection(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """How far (m) each hook is pushed out from its stop."""
        return np.array([data.joint(f"hook{k}_slide").qpos[0] for k in range(2)])

    def outcome(self, model: mujoco.MjModel, data: mujoco.MjData) -> PlacementCheck:
        c = self.config
        cover = self.object_pose(model, data, "cover")
        goal = self.goal_pose(model, data)
        local = goal.inv().apply(cover.p)
        depth = float(local[2])
        xy = float(np.linalg.norm(local[:2]))
        yaw = self.yaw_error(cover, goal)
        tilt = tilt_between(cover, goal)
        closed = bool(np.all(self.hook_deflection(model, data) < c.snap_tol))
        success = bool(depth < c.depth_tol and xy < 1e-3 and closed)
        # Placed: both studs in their holes (the plate below the stud tops, over the studs).
        studs_in = xy < c.clearance + 1e-3 and yaw < 0.05 and depth < c.stud_height
        return PlacementCheck(
            success=success,
            partial=bool(studs_in and not success),
            depth_residual=max(depth, 0.0),
            xy_error=xy,
            yaw_error=yaw,
            tilt=tilt,
        )

    def object_mesh(self, name: str) -> trimesh.Trimesh:
        c = self.config
        if name == "cover":
            return merged([box_mesh(h, p) for h, p in self._plate_boxes()])
        if name == "base":
            hx, hy, hz = c.base_half
            s, h = c.stud_half, c.stud_height / 2
            top = self._base_top()
            parts = [box_mesh((hx, hy, hz), (0, 0, hz))]
            parts += [box_mesh((s, s, h), (sx, 0, top + h)) for sx in (c.stud_x, -c.stud_x)]
            return merged(parts)
        raise KeyError(f"fan_cover has no object {name!r}; objects: {self.objects}")
