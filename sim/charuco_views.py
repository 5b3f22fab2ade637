"""Wrist-camera views of a ChArUco board in the simulated cell, with the flange pose of each:
what `crux calibrate hand-eye` takes from a robot, made where the answer is known.

The board is a textured quad lying on the table (its texture is the board's own image, so
its squares have their true size); the arm is put at joint configurations around one that
looks down at it, and each view is the wrist camera's colour image (`CameraRig`, the cell's
renderer) with `T_base_flange` from the model (the `flange` site). `true_hand_eye` is the
camera's pose in the flange frame as the cell's model mounts it: what calibration recovers.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from sim.cell import CameraConfig, build_spec
from sim.controller import ARM_JOINTS
from sim.sensors import CameraRig
from skills.robot import Pose

BOARD_CENTRE = (0.45, 0.0, 0.0005)  # m, base frame: on the table in front of the arm
# Joint configuration whose wrist camera looks down at BOARD_CENTRE from 0.32 m, and how far
# each joint is drawn around it: the wrist turns most (views must differ in orientation about
# several axes for the hand-eye problem to be well posed), the shoulder keeps the board in view.
LOOK_DOWN = (0.0, -0.3, 0.0, -2.7, 0.0, 2.6, 0.785)
SPREAD = (0.25, 0.15, 0.25, 0.15, 0.4, 0.35, 0.7)  # rad
CAMERA = CameraConfig(width=640, height=640, fovy=58.0)


@dataclass(frozen=True)
class View:
    """One wrist image and the flange's pose in the base frame when it was taken."""

    rgb: NDArray  # H x W x 3, uint8
    flange: Pose


def _add_board(spec: mujoco.MjSpec, image: NDArray, size: tuple[float, float]) -> None:
    """A quad of `size` (m) on the table, textured with `image` (rows top to bottom)."""
    h, w = image.shape[:2]
    rgb = np.repeat(image[..., None], 3, axis=2) if image.ndim == 2 else image
    tex = spec.add_texture(name="charuco", type=mujoco.mjtTexture.mjTEXTURE_2D)
    tex.width, tex.height, tex.nchannel = w, h, 3
    tex.data = np.ascontiguousarray(np.flipud(rgb)).tobytes()  # MuJoCo's v runs bottom-up
    spec.add_material(name="charuco", textures=["", "charuco"])  # the RGB slot
    hx, hy = size[0] / 2, size[1] / 2
    mesh = spec.add_mesh(name="charuco")
    mesh.uservert = [-hx, -hy, 0, hx, -hy, 0, hx, hy, 0, -hx, hy, 0]
    mesh.usertexcoord = [0, 0, 1, 0, 1, 1, 0, 1]
    mesh.userface = [0, 1, 2, 0, 2, 3]
    mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
    spec.worldbody.add_geom(
        name="charuco",
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname="charuco",
        material="charuco",
        pos=list(BOARD_CENTRE),
        contype=0,
        conaffinity=0,
    )


def render_views(
    image: NDArray, size: tuple[float, float], count: int, seed: int = 0
) -> tuple[list[View], NDArray, Pose]:
    """`count` wrist views of the board `image` (`size` in m) from joint configurations drawn
    uniformly around LOOK_DOWN (within SPREAD); returns the views, the camera's K and the
    true hand-eye pose (camera in the flange frame, OpenCV optical axes)."""
    spec = build_spec(wrist=CAMERA)
    _add_board(spec, image, size)
    model = spec.compile()
    data = mujoco.MjData(model)
    rig = CameraRig(model, {"wrist": CAMERA}, cull=False)
    arm = [model.joint(j).qposadr[0] for j in ARM_JOINTS]
    rng = np.random.default_rng(seed)
    flange = model.site("flange").id
    views = []
    try:
        for _ in range(count):
            data.qpos[arm] = np.asarray(LOOK_DOWN) + rng.uniform(-1.0, 1.0, len(arm)) * SPREAD
            mujoco.mj_forward(model, data)
            pose = Pose.from_rotation(
                data.site_xmat[flange].reshape(3, 3).copy(), data.site_xpos[flange].copy()
            )
            views.append(View(rig.capture(data, "wrist").rgb.copy(), pose))
        camera = rig.pose(data, "wrist")
        truth = _relative(views[-1].flange, camera)
        return views, rig.intrinsics("wrist"), truth
    finally:
        rig.close()


def _relative(a: Pose, b: Pose) -> Pose:
    """b in a's frame."""
    ra, rb = a.rotation, b.rotation
    return Pose.from_rotation(ra.T @ rb, ra.T @ (np.asarray(b.p) - np.asarray(a.p)))
