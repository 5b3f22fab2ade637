"""Cartesian impedance with per-axis force mode (hybrid force-position), acting every 1 ms step.

The law, on the 7 arm joints, in the command's task frame T (rotation R, 6x6 blockdiag R6):

    e   = P clip(x_target - x)           pose error at the TCP, force axes removed (P), clipped
                                         to max_error (CRISP: 0.1 m / 0.5 rad; precise preset
                                         0.01 m / 0.08 rad), as task-frame 6-vector
    F   = K e - D (R6^T J dq) + S w      K, D diagonal in T; S selects the force axes, w the
                                         desired wrench; extra damping on force axes
    tau = J^T R6 F + n n^T (k_n (q_home - q) - d_n dq) + g(q) + c(q, dq)

    with damping D = 2 sqrt(K Lambda_ii) ("critical") when the command gives none,
    Lambda = (J M^-1 J^T)^-1, and n the unit nullspace vector of the 6x7 J, so n n^T is the
    static nullspace projector I - J^T pinv(J^T): posture torques leave the TCP wrench alone
    and force mode stays exact. Torques are clamped per joint to tau_max (the joints'
    actuatorfrcrange in fr3.xml, which bounds the sum of everything acting through actuators).

How it runs (the reason: a Python law per step cost ~2/3 of mj_step's throughput). The law is
evaluated by MuJoCo itself, in C, at every physics step, as actuators on seven fixed tendons:
six whose coefficients are the rows of R6^T J (their length is the task-frame TCP displacement,
to first order) and one along n. Each is a `general` actuator with force
ctrl - K L - D dL/dt, so stiffness and damping act on the current joint state every 1 ms (and
the damping is integrated implicitly by implicitfast). Gravity is compensated every step by
MuJoCo's gravcomp routed through the actuators (so it counts towards tau_max).

Once per control period (15 Hz), and again whenever the TCP has moved 2 mm / 0.02 rad since
the last time or may have reached the error clip's boundary (`relinearise`): the Jacobian rows
and n (the kinematic linearisation), Lambda, the error and thus the set-points, and the
Coriolis feed-forward c(q, dq) on the joint motors. Beyond the clip the law is a constant
force K max_error e/|e| (exactly CRISP's clipped law); inside it the TCP pose is J-linearised
between refreshes. At rest and in contact phases (2 cm/s) that is one refresh per period; the
trajectory stays within 1 mm of the law re-linearised at every step (test_sim_robot_control).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from skills.robot import CartesianCommand, Pose

Q_HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
N_ARM = 7
ARM_JOINTS = tuple(f"fr3_joint{i}" for i in range(1, N_ARM + 1))
TASK_TENDONS = tuple(f"crux_task_{a}" for a in ("x", "y", "z", "rx", "ry", "rz"))
NULL_TENDON = "crux_nullspace"
ROBOT_BODIES = (
    "link1",
    "link2",
    "link3",
    "link4",
    "link5",
    "link6",
    "link7",
    "hand",
    "left_finger",
    "right_finger",
)


@dataclass(frozen=True)
class ControllerConfig:
    """Gains that are not part of a command. Defaults follow CRISP on the real FR3."""

    max_error: tuple[float, float] = (0.1, 0.5)  # clip of (translation m, rotation rad)
    nullspace_stiffness: float = 5.0  # Nm/rad towards q_home
    nullspace_damping: float | None = None  # None: 2 sqrt(stiffness)
    # Added on force axes (task frame), where no stiffness damps the motion: with 100 Ns/m a
    # 10 N command moves at most 0.1 m/s in free space.
    force_damping: tuple[float, ...] = (100.0, 100.0, 100.0, 3.0, 3.0, 3.0)
    q_home: NDArray = field(default_factory=lambda: Q_HOME.copy())
    # How far the TCP may move on one linearisation before it is refreshed (m, rad). Measured
    # against the law re-linearised every step, on 0.25-0.53 m/s moves: 0.06-0.6 mm apart
    # with 2 mm (12-23 % slower than no refresh), 0.43-12 mm with one refresh per period.
    relinearise_after: tuple[float, float] = (0.002, 0.02)

    @staticmethod
    def precise() -> ControllerConfig:
        """CRISP's precise mode: tight error clip for stiff (2500 N/m, 200 Nm/rad) commands."""
        return ControllerConfig(max_error=(0.01, 0.08))


def add_to_spec(spec: mujoco.MjSpec) -> None:
    """Add the controller's tendons and actuators and the robot's gravity compensation."""
    for name in (*TASK_TENDONS, NULL_TENDON):
        tendon = spec.add_tendon(name=name)
        for joint in ARM_JOINTS:
            tendon.wrap_joint(joint, 1.0)  # coefficients are rewritten every control period
        spec.add_actuator(
            name=name,
            trntype=mujoco.mjtTrn.mjTRN_TENDON,
            target=name,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            gainprm=[1.0] + [0.0] * 9,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            biasprm=[0.0] * 10,
        )
    for body in ROBOT_BODIES:
        spec.body(body).gravcomp = 1.0
    for joint in ARM_JOINTS:
        spec.joint(joint).actgravcomp = True


class CartesianImpedanceController:
    """Sets the MuJoCo-side impedance law (see module docstring) once per control period."""

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, config: ControllerConfig | None = None
    ) -> None:
        self.model, self.data = model, data
        self.config = config or ControllerConfig()
        self._site = model.site("tcp").id
        self._jac = np.zeros((6, model.nv))
        self._minv_jt = np.zeros((6, model.nv))
        self._dofs = np.array([model.joint(j).dofadr[0] for j in ARM_JOINTS])
        self._qadr = np.array([model.joint(j).qposadr[0] for j in ARM_JOINTS])
        self._task_act = np.array([model.actuator(t).id for t in TASK_TENDONS])
        self._null_act = model.actuator(NULL_TENDON).id
        self._motors = np.array([model.actuator(f"fr3_torque{i}").id for i in range(1, 8)])
        # wrap_prm indices of the task tendons' coefficients, row-major like R6^T J
        self._task_wraps = np.concatenate([self._wrap_indices(t) for t in TASK_TENDONS])
        self._null_wrap = self._wrap_indices(NULL_TENDON)
        kn = self.config.nullspace_stiffness
        dn = self.config.nullspace_damping
        self._kn, self._dn = kn, (2.0 * math.sqrt(kn) if dn is None else dn)
        self._q_home = np.asarray(self.config.q_home, dtype=float)
        self._cmd: CartesianCommand | None = None
        self._rot6 = np.eye(6)
        self._sel_force = np.zeros(6)

    def _wrap_indices(self, tendon: str) -> NDArray:
        m = self.model
        t = m.tendon(tendon).id
        adr, num = m.tendon_adr[t], m.tendon_num[t]
        joints = [m.jnt_dofadr[m.wrap_objid[i]] for i in range(adr, adr + num)]
        if joints != [m.joint(j).dofadr[0] for j in ARM_JOINTS]:
            raise ValueError(f"tendon {tendon} must wrap the arm joints in order")
        return np.arange(adr, adr + num)

    def set_command(self, cmd: CartesianCommand) -> None:
        """Adopt a new set-point; it acts from the next `relinearise()`."""
        self._cmd = cmd
        R = cmd.task_frame.rotation
        self._rot6 = np.zeros((6, 6))
        self._rot6[:3, :3] = R
        self._rot6[3:, 3:] = R
        self._sel_force = np.zeros(6)
        self._sel_force[list(cmd.force_axes)] = 1.0

    def error(self) -> NDArray:
        """Unclipped (position, rotation) error, target minus current, base frame (6,)."""
        if self._cmd is None:
            return np.zeros(6)
        return pose_error(self._cmd.target, self._tcp_pose())

    def _tcp_pose(self) -> Pose:
        d = self.data
        return Pose.from_rotation(
            d.site_xmat[self._site].reshape(3, 3), d.site_xpos[self._site].copy()
        )

    def relinearise(self) -> int:
        """Linearise the law around the current state (needs mj_forward-fresh `data`).

        Returns for how many physics steps the linearisation stays good at the current TCP
        speed (see `ControllerConfig.relinearise_after`); at rest, arbitrarily many.
        """
        cmd = self._cmd
        if cmd is None:
            raise RuntimeError("no command set")
        m, d, cfg = self.model, self.data, self.config
        mujoco.mj_jacSite(m, d, self._jac[:3], self._jac[3:], self._site)
        J = self._jac[:, self._dofs]
        rot6 = self._rot6
        Jt = rot6.T @ J  # task-frame rows
        q = d.qpos[self._qadr]

        twist = J @ d.qvel[self._dofs]
        speeds = (float(np.linalg.norm(twist[:3])), float(np.linalg.norm(twist[3:])))
        horizon = min(
            cap / max(v, 1e-9) for cap, v in zip(cfg.relinearise_after, speeds, strict=True)
        )

        # set-points, task frame, force axes removed. Where the error exceeds max_error the
        # clipped law K max_error e/|e| is a constant force: stiffness off, feed-forward on,
        # until the TCP can have reached the clip boundary (then this runs again).
        e = rot6.T @ self.error()
        imp = 1.0 - self._sel_force
        e *= imp
        k = cmd.stiffness * imp
        k_spring = k.copy()
        push = np.zeros(6)
        for part, cap, v in zip((slice(0, 3), slice(3, 6)), cfg.max_error, speeds, strict=True):
            n = float(np.linalg.norm(e[part]))
            if n > cap:
                push[part] = k[part] * e[part] * (cap / n)
                k_spring[part] = 0.0
                horizon = min(horizon, (n - cap) / max(v, 1e-9))
        length_target = Jt @ q + e

        # damping: critical for the stiffness (even where clipped) or given; extra on force axes
        if cmd.damping is None:
            mujoco.mj_solveM(m, d, self._minv_jt, self._jac)
            lam = np.linalg.inv(self._jac @ self._minv_jt.T + 1e-9 * np.eye(6))
            lam_task = np.clip(np.diag(rot6.T @ lam @ rot6), 1e-3, None)
            damp = 2.0 * np.sqrt(k * lam_task)
        else:
            damp = np.asarray(cmd.damping, dtype=float).reshape(6) * imp
        force_damping = cfg.force_damping if cmd.force_damping is None else cmd.force_damping
        damp = damp + self._sel_force * np.asarray(force_damping)
        feed = push + self._sel_force * cmd.wrench

        acts = self._task_act
        m.wrap_prm[self._task_wraps] = Jt.ravel()
        m.actuator_biasprm[acts, 1] = -k_spring
        m.actuator_biasprm[acts, 2] = -damp
        d.ctrl[acts] = k_spring * length_target + feed

        # posture in the nullspace of J
        # N = I - J^T (J J^T)^-1 J = n n^T (rank 1): n is its largest column, normalised
        N = np.eye(N_ARM) - J.T @ np.linalg.solve(J @ J.T + 1e-10 * np.eye(6), J)
        i = int(np.argmax(np.diag(N)))
        n_vec = N[:, i] / math.sqrt(N[i, i])
        m.wrap_prm[self._null_wrap] = n_vec
        m.actuator_biasprm[self._null_act, 1] = -self._kn
        m.actuator_biasprm[self._null_act, 2] = -self._dn
        d.ctrl[self._null_act] = self._kn * (n_vec @ self._q_home)

        # Coriolis and centrifugal feed-forward (gravity is MuJoCo's gravcomp, every step)
        d.ctrl[self._motors] = d.qfrc_bias[self._dofs] - d.qfrc_gravcomp[self._dofs]
        return max(1, min(int(horizon / m.opt.timestep), 1_000_000))


def pose_error(target: Pose, current: Pose) -> NDArray:
    """(target.p - current.p, rotation vector from current to target), base frame."""
    return np.concatenate([target.p - current.p, target.rotation_error(current)])
