"""Fine-view test scenes for perception: a table, a known object mesh, a D405-like camera.

Stands in for the simulated cell until `sim/` lands: a minimal MuJoCo world (table plane,
the object as a mesh geom on a mocap body, a distractor of another colour) rendered with
`mujoco.Renderer` (MUJOCO_GL=egl). Ground truth is the mocap body's pose: MuJoCo re-centres
mesh geoms, so the body frame, not the geom frame, is the mesh's own frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh
from numpy.typing import NDArray

from skills.robot import Pose, RGBDFrame

WIDTH, HEIGHT, FOVY_DEG = 848, 480, 58.0  # D405 depth stream: 87 x 58 degrees
D405_BASELINE_M, D405_SUBPIXEL = 0.018, 0.08
D405_MIN_Z_M = 0.07


def lego_brick_mesh() -> trimesh.Trimesh:
    """A 2x4 brick: 31.8 x 15.8 x 9.6 mm body, 8 studs 4.8 mm diameter 1.7 mm high, 8 mm pitch.

    Frame: origin at the centre of the bottom face, z up through the studs, x along the
    long side.
    """
    body = trimesh.creation.box(extents=(0.0318, 0.0158, 0.0096))
    body.apply_translation((0.0, 0.0, 0.0048))
    parts = [body]
    for sx in (-0.012, -0.004, 0.004, 0.012):
        for sy in (-0.004, 0.004):
            stud = trimesh.creation.cylinder(radius=0.0024, height=0.0017, sections=24)
            stud.apply_translation((sx, sy, 0.0096 + 0.00085))
            parts.append(stud)
    return trimesh.util.concatenate(parts)


def square_peg_mesh() -> trimesh.Trimesh:
    """A 20 x 20 mm square peg, 30 mm long; origin at the centre of its bottom face."""
    peg = trimesh.creation.box(extents=(0.020, 0.020, 0.030))
    peg.apply_translation((0.0, 0.0, 0.015))
    return peg


def _rot(axis: str, angle: float) -> NDArray:
    c, s = np.cos(angle), np.sin(angle)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _about(R: NDArray, centre: NDArray) -> Pose:
    """The rotation R about `centre` (mesh frame) as a transform."""
    return Pose.from_rotation(R, centre - R @ centre)


# Rotations that map each mesh onto itself, written down from the geometry (not computed),
# so that errors are measured up to what no sensor can tell apart.
BRICK_SYMMETRIES = [Pose.identity(), _about(_rot("z", np.pi), np.zeros(3))]
PEG_SYMMETRIES = [
    _about(_rot("x", flip) @ _rot("z", k * np.pi / 2), np.array([0.0, 0.0, 0.015]))
    for k in range(4)
    for flip in (0.0, np.pi)
]


@dataclass(frozen=True)
class SceneObject:
    name: str
    mesh: trimesh.Trimesh
    rgba: tuple[float, float, float, float]
    prompt: str
    symmetries: list[Pose]


def brick() -> SceneObject:
    return SceneObject(
        "brick", lego_brick_mesh(), (0.8, 0.1, 0.1, 1.0), "red lego brick", BRICK_SYMMETRIES
    )


def peg() -> SceneObject:
    return SceneObject("peg", square_peg_mesh(), (0.1, 0.25, 0.8, 1.0), "blue peg", PEG_SYMMETRIES)


def _mesh_asset(name: str, mesh: trimesh.Trimesh) -> str:
    verts = " ".join(f"{v:.7f}" for v in mesh.vertices.ravel())
    faces = " ".join(str(int(i)) for i in mesh.faces.ravel())
    return f'<mesh name="{name}" vertex="{verts}" face="{faces}"/>'


def _look_at(eye: NDArray, target: NDArray, roll: float) -> NDArray:
    """OpenCV camera rotation (x right, y down, z forward) looking from eye at target."""
    z = target - eye
    z = z / np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
    x = np.cross(z, up)
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.column_stack([x, y, z])
    return R @ _rot("z", roll)


def d405_noise(depth: NDArray[np.float32], K: NDArray, rng: np.random.Generator) -> NDArray:
    """Stereo depth noise like a RealSense D405: sigma_z = z^2 * subpixel / (f * baseline),
    0.1 mm quantisation, holes at depth edges, 1 % dropout, nothing nearer than 7 cm."""
    z = depth.astype(np.float64)
    sigma = z**2 * D405_SUBPIXEL / (K[0, 0] * D405_BASELINE_M)
    noisy = z + rng.normal(size=z.shape) * sigma
    noisy = np.round(noisy / 1e-4) * 1e-4
    gy, gx = np.gradient(z)
    edge = np.hypot(gx, gy) > 0.002
    holes = (edge & (rng.random(z.shape) < 0.7)) | (rng.random(z.shape) < 0.01)
    noisy[holes | (z < D405_MIN_Z_M)] = 0.0
    return noisy.astype(np.float32)


@dataclass(frozen=True)
class View:
    frame: RGBDFrame
    truth: Pose  # T_base_object of the target object
    truth_mask: NDArray[np.bool_]  # pixels where the target's geom is visible
    distractor_mask: NDArray[np.bool_]


class FineViewScene:
    """One target object and one distractor on a table, seen from ~10 cm by a D405-like camera."""

    def __init__(self, target: SceneObject, distractor: SceneObject) -> None:
        self.target, self.distractor = target, distractor
        xml = f"""
<mujoco>
  <visual>
    <global offwidth="{WIDTH}" offheight="{HEIGHT}"/><quality shadowsize="2048"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.4 0.4 0.4"/>
  </visual>
  <asset>
    {_mesh_asset("target", target.mesh)}
    {_mesh_asset("distractor", distractor.mesh)}
  </asset>
  <worldbody>
    <light pos="0.3 0.2 1.2" dir="0.2 -0.1 -1" directional="true" diffuse="0.6 0.6 0.6"/>
    <geom name="table" type="plane" size="1 1 0.01" rgba="0.55 0.55 0.52 1"/>
    <body name="target" mocap="true">
      <geom name="target" type="mesh" mesh="target" rgba="{" ".join(map(str, target.rgba))}"/>
    </body>
    <body name="distractor" mocap="true">
      <geom name="distractor" type="mesh" mesh="distractor"
            rgba="{" ".join(map(str, distractor.rgba))}"/>
    </body>
    <camera name="view" fovy="{FOVY_DEG}"/>
  </worldbody>
</mujoco>"""
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self.renderer = mujoco.Renderer(self.model, HEIGHT, WIDTH)
        f = (HEIGHT / 2) / np.tan(np.deg2rad(FOVY_DEG) / 2)
        # MuJoCo's principal point is the image centre in pixel-edge coordinates.
        self.K = np.array([[f, 0, (WIDTH - 1) / 2], [0, f, (HEIGHT - 1) / 2], [0, 0, 1.0]])
        self._geom = {
            n: mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, n)
            for n in ("target", "distractor")
        }

    def place(self, name: str, pose: Pose) -> None:
        mocap = self.model.body_mocapid[
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        ]
        self.data.mocap_pos[mocap] = pose.p
        self.data.mocap_quat[mocap] = pose.q

    def set_camera(self, camera_pose: Pose) -> None:
        """Place the camera from an OpenCV-convention T_base_camera."""
        R_mj = camera_pose.rotation @ np.diag([1.0, -1.0, -1.0])
        self.model.cam_pos[0] = camera_pose.p
        self.model.cam_quat[0] = Pose.from_rotation(R_mj).q

    def render(self, camera_pose: Pose, rng: np.random.Generator) -> tuple[RGBDFrame, NDArray]:
        """A noisy RGB-D frame and the per-pixel geom id (-1 for none)."""
        self.set_camera(camera_pose)
        mujoco.mj_forward(self.model, self.data)
        r = self.renderer
        r.update_scene(self.data, camera="view")
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(self.data, camera="view")
        depth = r.render().copy()
        r.disable_depth_rendering()
        r.enable_segmentation_rendering()
        r.update_scene(self.data, camera="view")
        seg = r.render()[..., 0].copy()
        r.disable_segmentation_rendering()
        noisy_rgb = np.clip(rgb + rng.normal(0, 2.0, rgb.shape), 0, 255).astype(np.uint8)
        frame = RGBDFrame(
            rgb=noisy_rgb,
            depth=d405_noise(depth, self.K, rng),
            K=self.K.copy(),
            camera_pose=camera_pose,
            time=0.0,
        )
        return frame, seg

    def random_view(self, seed: int, distance: float = 0.10) -> View:
        """The target upright at a random (x, y, yaw), the distractor 7-9 cm away, the camera
        `distance` (+-1 cm) from the target's centre at 50-90 degrees elevation."""
        rng = np.random.default_rng(seed)
        xy = np.array([rng.uniform(0.4, 0.6), rng.uniform(-0.15, 0.15)])
        truth = Pose.from_xyz_rpy([*xy, 0.0], [0.0, 0.0, rng.uniform(-np.pi, np.pi)])
        away = rng.uniform(-np.pi, np.pi)
        dxy = xy + rng.uniform(0.07, 0.09) * np.array([np.cos(away), np.sin(away)])
        self.place("target", truth)
        self.place("distractor", Pose.from_xyz_rpy([*dxy, 0.0], [0, 0, rng.uniform(-np.pi, np.pi)]))
        centre = truth.apply(self.target.mesh.bounds.mean(axis=0))
        elevation, azimuth = np.deg2rad(rng.uniform(50, 90)), rng.uniform(-np.pi, np.pi)
        direction = np.array(
            [
                np.cos(elevation) * np.cos(azimuth),
                np.cos(elevation) * np.sin(azimuth),
                np.sin(elevation),
            ]
        )
        eye = centre + rng.uniform(distance - 0.01, distance + 0.01) * direction
        aim = centre + rng.uniform(-0.005, 0.005, 3)
        camera = Pose.from_rotation(_look_at(eye, aim, rng.uniform(-0.4, 0.4)), eye)
        frame, seg = self.render(camera, rng)
        return View(frame, truth, seg == self._geom["target"], seg == self._geom["distractor"])


def pose_error(estimate: Pose, truth: Pose, symmetries: list[Pose]) -> tuple[float, float]:
    """(m, rad) error of an estimate, the smallest over the object's symmetries."""
    errors = [(truth @ s).distance(estimate) for s in symmetries]
    return min(errors, key=lambda e: e[0] / 1e-3 + e[1] / np.deg2rad(3.3))


def within(err: tuple[float, float], mm: float = 1.0, deg: float = 3.3) -> bool:
    return err[0] <= mm * 1e-3 and err[1] <= np.deg2rad(deg)
