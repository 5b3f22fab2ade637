"""The Robot protocol: the only view of a robot that skills get.

Everything below this line (the MuJoCo cell in `sim/`, a real FR3 driver) implements
`Robot`; nothing above it knows which. Conventions, fixed here once:

- Frames: positions in metres in the robot base frame; quaternions are (w, x, y, z) as in
  MuJoCo. `Pose` is the transform from its frame to the base frame (T_base_frame).
- Wrenches: (fx, fy, fz, tx, ty, tz) in N and Nm, measured at the TCP, expressed in the
  base frame, tared (zero in free space with the payload at the last `tare()`). The sign is
  the wrench the robot exerts on its surroundings: pressing down on a table reads fz < 0, and
  a force-mode command with fz = -10 N presses down with 10 N.
- Time: `step()` advances one control period (1/15 s by default); `RobotState.time` is the
  robot's clock (simulation time in `sim/`), never the wall clock.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

Vec = NDArray[np.float64]


def _quat_normalise(q: ArrayLike) -> Vec:
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q)
    if not np.isfinite(n) or n < 1e-12:
        raise ValueError(f"quaternion {q} has no direction")
    q = q / n
    return q if q[0] >= 0 else -q


@dataclass(frozen=True, init=False)
class Pose:
    """A rigid transform: position `p` (m) and unit quaternion `q` (w, x, y, z)."""

    p: Vec
    q: Vec

    def __init__(self, p: ArrayLike = (0.0, 0.0, 0.0), q: ArrayLike = (1.0, 0.0, 0.0, 0.0)) -> None:
        """Built from anything array-like (tuples, lists, arrays); kept as float arrays, so
        callers may pass literals while readers always get `Vec`."""
        object.__setattr__(self, "p", np.asarray(p, dtype=float).reshape(3))
        object.__setattr__(self, "q", _quat_normalise(np.asarray(q).reshape(4)))

    @staticmethod
    def identity() -> Pose:
        return Pose()

    @staticmethod
    def from_matrix(T: NDArray) -> Pose:
        """From a 4x4 homogeneous matrix."""
        q = np.empty(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(T[:3, :3], dtype=float).ravel())
        return Pose(T[:3, 3], q)

    @staticmethod
    def from_rotation(R: NDArray, p: ArrayLike | None = None) -> Pose:
        q = np.empty(4)
        mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).ravel())
        return Pose(np.zeros(3) if p is None else p, q)

    @staticmethod
    def from_xyz_rpy(xyz: ArrayLike, rpy: ArrayLike = (0.0, 0.0, 0.0)) -> Pose:
        """From a position and roll-pitch-yaw angles (rad, extrinsic x-y-z)."""
        q = np.empty(4)
        mujoco.mju_euler2Quat(q, np.asarray(rpy, dtype=float), "XYZ")
        return Pose(xyz, q)

    @property
    def rotation(self) -> NDArray:
        """3x3 rotation matrix."""
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, self.q)
        return R.reshape(3, 3)

    def matrix(self) -> NDArray:
        """4x4 homogeneous matrix."""
        T = np.eye(4)
        T[:3, :3] = self.rotation
        T[:3, 3] = self.p
        return T

    @property
    def yaw(self) -> float:
        """Rotation about the base z axis (rad) of the frame's x axis."""
        R = self.rotation
        return float(np.arctan2(R[1, 0], R[0, 0]))

    def inv(self) -> Pose:
        qi = np.empty(4)
        mujoco.mju_negQuat(qi, self.q)
        pi = np.empty(3)
        mujoco.mju_rotVecQuat(pi, -self.p, qi)
        return Pose(pi, qi)

    def __matmul__(self, other: Pose) -> Pose:
        """Composition: (A @ B) maps B's frame to A's parent frame."""
        q = np.empty(4)
        mujoco.mju_mulQuat(q, self.q, other.q)
        p = np.empty(3)
        mujoco.mju_rotVecQuat(p, other.p, self.q)
        return Pose(self.p + p, q)

    def interpolate(self, goal: Pose, s: float) -> Pose:
        """The pose a fraction `s` in [0, 1] of the way to `goal`: straight line, slerp."""
        a, b = self.q, goal.q
        d = float(np.dot(a, b))
        if d < 0:
            b, d = -b, -d
        if d > 0.9995:  # nearly equal: a normalised lerp avoids dividing by sin(~0)
            q = a + s * (b - a)
        else:
            th = np.arccos(d)
            q = (np.sin((1 - s) * th) * a + np.sin(s * th) * b) / np.sin(th)
        return Pose(self.p + s * (goal.p - self.p), q)

    def apply(self, point: NDArray) -> Vec:
        """Transform a point given in this frame into the parent frame."""
        out = np.empty(3)
        mujoco.mju_rotVecQuat(out, np.asarray(point, dtype=float), self.q)
        return self.p + out

    def rotation_error(self, other: Pose) -> Vec:
        """Axis-angle vector (rad, base frame) rotating `other`'s orientation onto this one."""
        qd = np.empty(4)
        qc = np.empty(4)
        mujoco.mju_negQuat(qc, other.q)
        mujoco.mju_mulQuat(qd, self.q, qc)
        v = np.empty(3)
        mujoco.mju_quat2Vel(v, qd, 1.0)
        return v

    def distance(self, other: Pose) -> tuple[float, float]:
        """(translation distance in m, rotation angle in rad) to `other`."""
        return (
            float(np.linalg.norm(self.p - other.p)),
            float(np.linalg.norm(self.rotation_error(other))),
        )


@dataclass(frozen=True)
class RobotState:
    """One consistent snapshot of the robot, taken at `time`."""

    time: float  # robot clock, s
    q: Vec  # joint positions (7,), rad
    dq: Vec  # joint velocities (7,), rad/s
    ee_pose: Pose  # TCP pose in the base frame
    ee_twist: Vec  # (vx, vy, vz, wx, wy, wz) of the TCP, base frame
    wrench: Vec  # tared F/T at the TCP, base frame (see module docstring)
    gripper_width: float  # distance between the finger pads, m
    gripper_grasping: bool  # fingers stopped on something before reaching the commanded width
    ctrl_error: Vec  # (position error m, rotation error rad) target minus current, base frame


@dataclass(frozen=True)
class CartesianCommand:
    """A set-point for the Cartesian impedance / hybrid force controller.

    Axes listed in `force_axes` (indices 0..5 of x, y, z, rx, ry, rz in `task_frame`) track
    `wrench` instead of the pose target; all other axes are impedance-controlled towards
    `target`. With no force axes this is plain Cartesian impedance control.
    """

    target: Pose
    stiffness: Vec = field(default_factory=lambda: np.array([600.0] * 3 + [30.0] * 3))
    damping: Vec | None = None  # None: critically damped for the stiffness
    force_axes: tuple[int, ...] = ()
    wrench: Vec = field(default_factory=lambda: np.zeros(6))  # desired, task frame
    task_frame: Pose = field(default_factory=Pose.identity)  # orientation of the force axes
    # damping on the force axes (N s/m, N m s/rad): a part that gives way under the wrench
    # moves at most |wrench| / damping; None: the controller's own
    force_damping: Vec | None = None

    def __post_init__(self) -> None:
        for a in self.force_axes:
            if a not in range(6):
                raise ValueError(f"force axis {a} is not one of 0..5 (x, y, z, rx, ry, rz)")
        stiffness = np.asarray(self.stiffness, dtype=float).reshape(6)
        if np.any(stiffness < 0) or not np.all(np.isfinite(stiffness)):
            raise ValueError(f"stiffness must be finite and >= 0, got {stiffness}")
        object.__setattr__(self, "stiffness", stiffness)
        object.__setattr__(self, "wrench", np.asarray(self.wrench, dtype=float).reshape(6))
        if self.force_damping is not None:
            damping = np.asarray(self.force_damping, dtype=float).reshape(6)
            if np.any(damping < 0) or not np.all(np.isfinite(damping)):
                raise ValueError(f"force_damping must be finite and >= 0, got {damping}")
            object.__setattr__(self, "force_damping", damping)

    @staticmethod
    def hold(state: RobotState) -> CartesianCommand:
        """Hold the current TCP pose (the halt path of every motion skill)."""
        return CartesianCommand(target=state.ee_pose)


@dataclass(frozen=True)
class RGBDFrame:
    """A colour image with aligned depth, intrinsics and the camera pose at capture time."""

    rgb: NDArray[np.uint8]  # (H, W, 3)
    depth: NDArray[np.float32]  # (H, W), metres along the optical axis; 0 where invalid
    K: NDArray[np.float64]  # 3x3 OpenCV intrinsics
    camera_pose: Pose  # T_base_camera, OpenCV optical frame (x right, y down, z forward)
    time: float


@runtime_checkable
class Robot(Protocol):
    """What every skill talks to; a simulated cell and a real arm implement it alike."""

    @property
    def period(self) -> float:
        """Control period in seconds: how much robot time one `step()` advances."""
        ...

    @property
    def cameras(self) -> tuple[str, ...]:
        """Names accepted by `capture`."""
        ...

    def state(self) -> RobotState: ...

    def command(self, cmd: CartesianCommand) -> None:
        """Set the controller's set-point; takes effect from the next `step()`."""
        ...

    def gripper(self, width: float, force: float) -> None:
        """Move the fingers to `width` (m between pads), squeezing with at most `force` N."""
        ...

    def capture(self, camera: str) -> RGBDFrame: ...

    def tare(self) -> None:
        """Zero the F/T reading as it is now (call in free space, e.g. after a grasp)."""
        ...

    def step(self) -> None:
        """Advance one control period (sim: physics with the controller at 1 kHz)."""
        ...


@runtime_checkable
class Resettable(Protocol):
    """A robot that starts new episodes: the simulated cell, and the envelope around it (a
    real arm cannot put the parts back, so it has no `reset`)."""

    def reset(self, seed: int | None = None) -> None:
        """Back to the start state of episode `seed`."""
        ...
