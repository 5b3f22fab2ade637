"""Shelf stocking: pick a yellow salt box and lower it into a tight gap between two boxes.

The shelf is a fixed board with a back lip and two uprights; on it stand two neighbour boxes
(free bodies with friction: a box that lands on one tilts or shoves it) with a gap between
them `clearance` wider than the salt box on each side. The salt box goes in from above and
is pushed down until it stands on the board. The paper's shelf is loaded horizontally; here
the gap is open at the top so that the critical segment has the same shape as the others
(z is the force axis, x, y and yaw align), which the shared insert skills and the learned
insert's (x, y, z, yaw) action assume. See `docs/tasks.md`.

Outcomes: success = the salt box stands on the board (bottom within `depth_tol`) inside the
gap, upright; partial = it is over the shelf and off the table, on a neighbour or wedged half
in, but not down.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import trimesh

from sim.scene_configs import ShelfStockConfig
from sim.scenes.base import PlacementCheck, Scene
from sim.scenes.parts import BOX, add_part_geom, box_mesh, merged, tilt_between, yaw_quat
from skills.robot import Pose


class ShelfStock(Scene):
    """Lower a box into the gap between two free boxes on a shelf and push it down."""

    name = "shelf_stock"
    config_type = ShelfStockConfig
    pick_object = "salt_box"
    target_object = "shelf"
    yaw_symmetry = math.pi
    config: ShelfStockConfig

    @property
    def task_objects(self) -> tuple[str, ...]:
        return ("salt_box", "shelf", "left_box", "right_box")

    def _neighbour_x(self) -> float:
        """|x| of each neighbour's centre in the shelf frame."""
        c = self.config
        return c.box_size[0] / 2 + c.clearance + c.neighbour_width / 2

    def _shelf_boxes(self) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
        """(half sizes, centre) of the board, back lip and uprights in the shelf frame."""
        c = self.config
        depth = c.box_size[1] / 2 + 0.013  # board half depth: 13 mm beyond the boxes
        inner = self._neighbour_x() + c.neighbour_width / 2 + c.slack  # uprights' inner faces
        t = 0.004  # half thickness of lip and uprights
        half_len = inner + 2 * t
        up = c.neighbour_height
        return [
            ((half_len, depth, c.board / 2), (0.0, 0.0, c.board / 2)),
            ((inner, t, 0.0075), (0.0, depth - t, c.board + 0.0075)),
            ((t, depth, up / 2), (inner + t, 0.0, c.board + up / 2)),
            ((t, depth, up / 2), (-inner - t, 0.0, c.board + up / 2)),
        ]

    def build(self, spec: mujoco.MjSpec) -> None:
        c = self.config
        sx, sy, syaw = c.shelf_pose
        shelf = spec.worldbody.add_body(name="shelf", pos=[sx, sy, 0.0], quat=yaw_quat(syaw))
        for k, (half, pos) in enumerate(self._shelf_boxes()):
            add_part_geom(shelf, f"shelf_box{k}", BOX, half, pos, c.shelf_rgba, friction=c.friction)
        frame = Pose((sx, sy, 0.0), yaw_quat(syaw))
        nx, nh = self._neighbour_x(), c.neighbour_height
        half = (c.neighbour_width / 2, c.box_size[1] / 2, nh / 2)
        for name, sign, rgba in (
            ("left_box", 1.0, c.neighbour_rgba[0]),
            ("right_box", -1.0, c.neighbour_rgba[1]),
        ):
            p = frame.apply(np.array([sign * nx, 0.0, c.board]))
            body = spec.worldbody.add_body(name=name, pos=list(p), quat=yaw_quat(syaw))
            body.add_freejoint(name=f"{name}_free")
            add_part_geom(
                body,
                name,
                BOX,
                half,
                (0, 0, nh / 2),
                rgba,
                friction=c.friction,
                mass=c.neighbour_mass,
            )
        fx, fy, fyaw = c.fixture_pose
        box = spec.worldbody.add_body(name="salt_box", pos=[fx, fy, 0.0], quat=yaw_quat(fyaw))
        box.add_freejoint(name="salt_box_free")
        bx, by, bz = (s / 2 for s in c.box_size)
        add_part_geom(
            box,
            "salt_box",
            BOX,
            (bx, by, bz),
            (0, 0, bz),
            c.box_rgba,
            friction=c.friction,
            mass=c.box_mass,
        )

    def goal_pose(self, model: mujoco.MjModel, data: mujoco.MjData) -> Pose:
        shelf = self.object_pose(model, data, "shelf")
        return Pose(shelf.apply(np.array([0.0, 0.0, self.config.board])), shelf.q)

    @property
    def insertion_depth(self) -> float:
        return self.config.neighbour_height

    def grasp_pose(self) -> Pose:
        return Pose((0.0, 0.0, self.config.grasp_height), (0.0, 1.0, 0.0, 0.0))

    def outcome(self, model: mujoco.MjModel, data: mujoco.MjData) -> PlacementCheck:
        c = self.config
        box = self.object_pose(model, data, "salt_box")
        goal = self.goal_pose(model, data)
        local = goal.inv().apply(box.p)
        depth = float(local[2])
        tilt = tilt_between(box, goal)
        # In the gap: between where the neighbours can be pushed (clearance + slack each side).
        in_gap = abs(local[0]) < c.clearance + c.slack and abs(local[1]) < 0.01
        success = bool(depth < c.depth_tol and in_gap and tilt < 0.1)
        board_half = self._shelf_boxes()[0][0]
        over_shelf = abs(local[0]) < board_half[0] and abs(local[1]) < board_half[1]
        # Off the table, at most on top of a neighbour (its bottom is below the frame when tipped).
        lifted = -c.board / 2 < depth < c.neighbour_height + 0.01
        return PlacementCheck(
            success=success,
            partial=bool(over_shelf and lifted and not success),
            depth_residual=max(depth, 0.0),
            xy_error=float(np.linalg.norm(local[:2])),
            yaw_error=self.yaw_error(box, goal),
            tilt=tilt,
        )

    def object_mesh(self, name: str) -> trimesh.Trimesh:
        c = self.config
        if name == "salt_box":
            bx, by, bz = (s / 2 for s in c.box_size)
            return box_mesh((bx, by, bz), (0, 0, bz))
        if name == "shelf":
            return merged([box_mesh(h, p) for h, p in self._shelf_boxes()])
        if name in ("left_box", "right_box"):
            nh = c.neighbour_height
            return box_mesh((c.neighbour_width / 2, c.box_size[1] / 2, nh / 2), (0, 0, nh / 2))
        raise KeyError(f"shelf_stock has no object {name!r}; objects: {self.objects}")
