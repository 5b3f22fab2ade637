"""Square peg-in-hole: pick a 20 mm square peg and insert it into a hole built from boxes.

The hole is a frame of four boxes on a bottom plate (box-box contacts are analytic and
fast); the clearance per side is configurable (0.1 mm default) and an optional 45 degree
chamfer is built from four boxes turned 45 degrees about the rim edges. The round variant
(`peg_shape: round`) is a cylinder peg in a ring of `hole_segments` (>= 24) boxes whose inner
faces are tangent to the bore, so the clearance holds at every face (box-box contacts are
analytic, 14-25 us per step; cylinders or meshes cost 30-70 us); no chamfer on that one.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import trimesh

from sim.scene_configs import PegInHoleConfig
from sim.scenes.base import PlacementCheck, Scene
from sim.scenes.parts import (
    BOX,
    CYLINDER,
    add_part_geom,
    box_mesh,
    cylinder_mesh,
    merged,
    tilt_between,
    yaw_quat,
)
from skills.robot import Pose

TurnedBox = tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]  # half, centre, quat


class PegInHole(Scene):
    """Insert a square peg into a square hole with tight clearance."""

    name = "peg_in_hole"
    config_type = PegInHoleConfig
    pick_object = "peg"
    target_object = "hole"
    yaw_symmetry = math.pi / 2
    config: PegInHoleConfig

    def _hole_boxes(self) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
        """(half sizes, centre) of the hole's bottom plate and walls, in the hole frame."""
        c = self.config
        a = c.peg_side / 2 + c.clearance
        big = c.block_half
        top = c.floor + c.hole_depth
        cut = c.chamfer
        boxes = [((big, big, c.floor / 2), (0.0, 0.0, c.floor / 2))]
        if c.peg_shape == "round":
            return boxes  # the walls are turned boxes: `_ring_boxes`
        # Walls below the chamfer, and the rim part outside the chamfer.
        for lo, hi, inner in ((c.floor, top - cut, a), (top - cut, top, a + cut)):
            if hi - lo <= 0:
                continue
            hz, zc = (hi - lo) / 2, (hi + lo) / 2
            hw = (big - inner) / 2
            boxes += [
                ((hw, big, hz), (inner + hw, 0.0, zc)),
                ((hw, big, hz), (-inner - hw, 0.0, zc)),
                ((inner, hw, hz), (0.0, inner + hw, zc)),
                ((inner, hw, hz), (0.0, -inner - hw, zc)),
            ]
        return boxes

    def _ring_boxes(self) -> list[TurnedBox]:
        """(half sizes, centre, quat) of a round hole's wall: boxes whose inner faces are the
        sides of a regular polygon circumscribing the bore. Each is as wide as the polygon at
        its outer radius, so neighbours overlap outside the bore (same body: no contact)."""
        c = self.config
        a = c.peg_side / 2 + c.clearance
        t = c.block_half - a  # radial wall thickness
        hz = c.hole_depth / 2
        half_width = (a + t) * math.tan(math.pi / c.hole_segments)
        out: list[TurnedBox] = []
        for k in range(c.hole_segments):
            angle = 2 * math.pi * k / c.hole_segments
            r = a + t / 2
            centre = (r * math.cos(angle), r * math.sin(angle), c.floor + hz)
            out.append(((t / 2, half_width, hz), centre, tuple(yaw_quat(angle))))
        return out

    def _chamfer_boxes(
        self,
    ) -> list[TurnedBox]:
        """(half sizes, centre, quat) of the 45 degree chamfer boxes (diamond cross-section)."""
        c = self.config
        if c.chamfer <= 0:
            return []
        a = c.peg_side / 2 + c.clearance
        top = c.floor + c.hole_depth
        h = c.chamfer / math.sqrt(2)  # half side of the square cross-section
        s, q = math.sin(math.pi / 8), math.cos(math.pi / 8)
        out: list[TurnedBox] = []
        for sign in (1.0, -1.0):
            # Centre of the square whose face runs from (a, top - chamfer) to (a + chamfer, top).
            centre = a + c.chamfer
            out.append(((h, a + c.chamfer, h), (sign * centre, 0.0, top - c.chamfer), (q, 0, s, 0)))
            out.append(((a + c.chamfer, h, h), (0.0, sign * centre, top - c.chamfer), (q, s, 0, 0)))
        return out

    def build(self, spec: mujoco.MjSpec) -> None:
        c = self.config
        hx, hy, hyaw = c.hole_pose
        hole = spec.worldbody.add_body(name="hole", pos=[hx, hy, 0.0], quat=yaw_quat(hyaw))
        for k, (half, pos) in enumerate(self._hole_boxes()):
            add_part_geom(hole, f"hole_box{k}", BOX, half, pos, c.hole_rgba, friction=c.friction)
        tilted = {"hole_chamfer": self._chamfer_boxes()}
        if c.peg_shape == "round":
            tilted["hole_ring"] = self._ring_boxes()
        for prefix, boxes in tilted.items():
            for k, (size, at, quat) in enumerate(boxes):
                add_part_geom(
                    hole,
                    f"{prefix}{k}",
                    BOX,
                    size,
                    at,
                    c.hole_rgba,
                    quat=quat,
                    friction=c.friction,
                )
        hole.add_site(name="hole_bottom", pos=[0.0, 0.0, c.floor], size=[5e-4])
        fx, fy, fyaw = c.fixture_pose
        peg = spec.worldbody.add_body(name="peg", pos=[fx, fy, 0.0], quat=yaw_quat(fyaw))
        peg.add_freejoint(name="peg_free")
        s, L = c.peg_side / 2, c.peg_length / 2
        round_peg = c.peg_shape == "round"
        add_part_geom(
            peg,
            "peg",
            CYLINDER if round_peg else BOX,
            (s, L) if round_peg else (s, s, L),
            (0, 0, L),
            c.peg_rgba,
            friction=c.friction,
            density=c.peg_density,
        )
        peg.add_site(name="peg_tip", pos=[0.0, 0.0, 0.0], size=[5e-4])

    def goal_pose(self, model: mujoco.MjModel, data: mujoco.MjData) -> Pose:
        hole = self.object_pose(model, data, "hole")
        return Pose(hole.apply(np.array([0.0, 0.0, self.config.floor])), hole.q)

    @property
    def insertion_depth(self) -> float:
        return self.config.hole_depth

    def grasp_pose(self) -> Pose:
        return Pose((0.0, 0.0, self.config.grasp_height), (0.0, 1.0, 0.0, 0.0))

    def outcome(self, model: mujoco.MjModel, data: mujoco.MjData) -> PlacementCheck:
        c = self.config
        peg = self.object_pose(model, data, "peg")
        goal = self.goal_pose(model, data)
        local = goal.inv().apply(peg.p)
        depth = float(local[2])
        xy = float(np.linalg.norm(local[:2]))
        yaw = self.yaw_error(peg, goal)
        success = bool(depth < c.depth_tol and xy < c.peg_side / 4)
        # On or in the hole: the peg's axis over the opening and its tip at most 2 mm above the rim.
        over = max(abs(local[0]), abs(local[1])) < c.peg_side / 2 + c.clearance + c.chamfer
        near = depth < c.hole_depth + 0.002
        return PlacementCheck(
            success=success,
            partial=bool(over and near and not success),
            depth_residual=max(depth, 0.0),
            xy_error=xy,
            yaw_error=yaw,
            tilt=tilt_between(peg, goal),
        )

    def object_mesh(self, name: str) -> trimesh.Trimesh:
        c = self.config
        if name == "peg":
            s, L = c.peg_side / 2, c.peg_length / 2
            if c.peg_shape == "round":
                return cylinder_mesh(s, L, (0, 0, L))
            return box_mesh((s, s, L), (0, 0, L))
        if name == "hole":
            parts = [box_mesh(h, p) for h, p in self._hole_boxes()]
            if c.peg_shape == "round":
                for half, pos, quat in self._ring_boxes():
                    box = box_mesh(half, (0.0, 0.0, 0.0))
                    box.apply_transform(trimesh.transformations.quaternion_matrix(quat))
                    box.apply_translation(pos)
                    parts.append(box)
            return merged(parts)
        raise KeyError(f"peg_in_hole has no object {name!r}; objects: {self.objects}")
