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

Once per control period (15 Hz), from the state at its start: the Jacobian rows and n (the
kinematic linearisation), Lambda, the clipped error and thus the set-points, and the Coriolis
feed-forward c(q, dq) on the joint motors. Within a period the TCP pose is J-linearised around
the period's start; the period is short enough that this is second order (0.25 mm worst case at
0.2 m/s in the tests), and it is exact again at each period's start.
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
        self._task_wraps = [self._wrap_slice(t) for t in TASK_TENDONS]
        self._null_wrap = self._wrap_slice(NULL_TENDON)
        kn = self.config.nullspace_stiffness
        dn = self.config.nullspace_damping
        self._kn, self._dn = kn, (2.0 * math.sqrt(kn) if dn is None else dn)
        self._q_home = np.asarray(self.config.q_home, dtype=float)
        self._cmd: CartesianCommand | None = None
        self._rot6 = np.eye(6)
        self._sel_force = np.zeros(6)

    def _wrap_slice(self, tendon: str) -> slice:
        m = self.model
        t = m.tendon(tendon).id
        adr, num = m.tendon_adr[t], m.tendon_num[t]
        joints = [m.jnt_dofadr[m.wrap_objid[i]] for i in range(adr, adr + num)]
        if joints != [m.joint(j).dofadr[0] for j in ARM_JOINTS]:
            raise ValueError(f"tendon {tendon} must wrap the arm joints in order")
        return slice(adr, adr + num)

    def set_command(self, cmd: CartesianCommand) -> None:
        """Adopt a new set-point; it acts from the next `update_period()`."""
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

    def update_period(self) -> None:
        """Linearise the law around the current state (needs mj_forward-fresh `data`)."""
        cmd = self._cmd
        if cmd is None:
            raise RuntimeError("no command set")
        m, d, cfg = self.model, self.data, self.config
        mujoco.mj_jacSite(m, d, self._jac[:3], self._jac[3:], self._site)
        J = self._jac[:, self._dofs]
        rot6 = self._rot6
        Jt = rot6.T @ J  # task-frame rows
        q = d.qpos[self._qadr]

        # set-points: clipped, force axes removed, task frame
        e = rot6.T @ self.error()
        imp = 1.0 - self._sel_force
        e *= imp
        max_p, max_r = cfg.max_error
        for part, cap in ((slice(0, 3), max_p), (slice(3, 6), max_r)):
            n = float(np.linalg.norm(e[part]))
            if n > cap:
                e[part] *= cap / n
        length_target = Jt @ q + e

        # gains: stiffness on impedance axes, critical or given damping, extra on force axes
        k = cmd.stiffness * imp
        if cmd.damping is None:
            mujoco.mj_solveM(m, d, self._minv_jt, self._jac)
            lam = np.linalg.inv(self._jac @ self._minv_jt.T + 1e-9 * np.eye(6))
            lam_task = np.clip(np.einsum("ji,jk,ki->i", rot6, lam, rot6), 1e-3, None)
            damp = 2.0 * np.sqrt(k * lam_task)
        else:
            damp = np.asarray(cmd.damping, dtype=float).reshape(6) * imp
        damp = damp + self._sel_force * np.asarray(cfg.force_damping)
        wrench = self._sel_force * cmd.wrench

        for i, act in enumerate(self._task_act):
            m.wrap_prm[self._task_wraps[i]] = Jt[i]
            m.actuator_biasprm[act, 1] = -k[i]
            m.actuator_biasprm[act, 2] = -damp[i]
            d.ctrl[act] = k[i] * length_target[i] + wrench[i]

        # posture in the nullspace of J
        n_vec = np.linalg.svd(J)[2][-1]
        m.wrap_prm[self._null_wrap] = n_vec
        m.actuator_biasprm[self._null_act, 1] = -self._kn
        m.actuator_biasprm[self._null_act, 2] = -self._dn
        d.ctrl[self._null_act] = self._kn * (n_vec @ self._q_home)

        # Coriolis and centrifugal feed-forward (gravity is MuJoCo's gravcomp, every step)
        d.ctrl[self._motors] = d.qfrc_bias[self._dofs] - d.qfrc_gravcomp[self._dofs]


def pose_error(target: Pose, current: Pose) -> NDArray:
    """(target.p - current.p, rotation vector from current to target), base frame."""
    return np.concatenate([target.p - current.p, target.rotation_error(current)])
