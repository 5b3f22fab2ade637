"""The hybrid force-position Cartesian impedance law: one definition for the sim and the FR3.

On the 7 arm joints, in the command's task frame T (rotation R, 6x6 blockdiag R6):

    e   = P clip(x_target - x)           pose error at the TCP, force axes removed (P), clipped
                                         to max_error (CRISP: 0.1 m / 0.5 rad), task frame
    F   = K e - D (R6^T J dq) + S w      K, D diagonal in T; S selects the force axes, w the
                                         desired wrench; extra damping on force axes
    tau = J^T R6 F + n n^T (k_n (q_home - q) - d_n dq) + bias

with D = 2 sqrt(K Lambda_ii) ("critical") when the command gives none, Lambda =
(J M^-1 J^T)^-1, and n the unit nullspace vector of the 6x7 J (n n^T = I - J^T pinv(J^T)), so
posture torques leave the TCP wrench alone. `bias` is what the backend adds on top: Coriolis
(and gravity where the plant does not compensate it itself).

The law comes in two halves because the backends evaluate it at different places.
`linearise` turns a state and a command into the law's linear form at that state: task rows
R6^T J, spring set-points and gains, feed-forward, the nullspace direction. `torques`
evaluates that form at a joint state. The FR3 backend calls both every 1 ms cycle
(`impedance_torques`); the simulated cell calls `linearise` at its refresh points and has
MuJoCo evaluate the same linear form in C at every physics step (sim/controller.py). Beyond
the clip the law is the constant force K max_error e/|e| (CRISP's clipped law): its spring is
off and the push is feed-forward, so a linear form stays exact there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from skills.robot import CartesianCommand, Pose

N_ARM = 7
Q_HOME = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
# regularisers: Lambda's inverse (a singular J), J J^T in the nullspace projector
LAMBDA_EPS = 1e-9
NULLSPACE_EPS = 1e-10
MIN_TASK_INERTIA = 1e-3  # kg, kg m^2: floor of Lambda's diagonal for critical damping


@dataclass(frozen=True)
class Gains:
    """What the law needs that no command carries (`ControllerConfig.gains`)."""

    max_error: tuple[float, float]  # clip of (translation m, rotation rad)
    nullspace_stiffness: float  # Nm/rad towards q_home
    nullspace_damping: float  # Nm s/rad
    force_damping: NDArray  # (6,) on force axes, task frame
    q_home: NDArray  # (7,) the posture the nullspace pulls towards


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
    # The simulated cell's refresh of the linear form (sim/controller.py): how far the TCP may
    # move on one linearisation (m, rad). Measured against the law re-linearised every step,
    # on 0.25-0.53 m/s moves: 0.06-0.6 mm apart with 2 mm (12-23 % slower than no refresh),
    # 0.43-12 mm with one refresh per period. The FR3 re-linearises every cycle.
    relinearise_after: tuple[float, float] = (0.002, 0.02)

    @staticmethod
    def precise() -> ControllerConfig:
        """CRISP's precise mode: tight error clip for stiff (2500 N/m, 200 Nm/rad) commands."""
        return ControllerConfig(max_error=(0.01, 0.08))

    def gains(self) -> Gains:
        kn, dn = self.nullspace_stiffness, self.nullspace_damping
        return Gains(
            max_error=self.max_error,
            nullspace_stiffness=kn,
            nullspace_damping=2.0 * math.sqrt(kn) if dn is None else dn,
            force_damping=np.asarray(self.force_damping, dtype=float),
            q_home=np.asarray(self.q_home, dtype=float),
        )


@dataclass(frozen=True)
class Setpoint:
    """A `CartesianCommand` as arrays (its target enters `linearise` as the pose error)."""

    stiffness: NDArray  # (6,) task frame
    damping: NDArray | None  # (6,); None: critical for the stiffness
    force_select: NDArray  # (6,) 1.0 on force axes, 0.0 on impedance axes
    wrench: NDArray  # (6,) desired on force axes, task frame
    rot6: NDArray  # (6, 6) blockdiag(R, R) of the task frame
    force_damping: NDArray | None  # (6,); None: Gains.force_damping

    @staticmethod
    def of(cmd: CartesianCommand) -> Setpoint:
        R = cmd.task_frame.rotation
        rot6 = np.zeros((6, 6))
        rot6[:3, :3] = R
        rot6[3:, 3:] = R
        sel = np.zeros(6)
        sel[list(cmd.force_axes)] = 1.0
        return Setpoint(
            stiffness=cmd.stiffness,
            damping=None if cmd.damping is None else np.asarray(cmd.damping, float).reshape(6),
            force_select=sel,
            wrench=cmd.wrench,
            rot6=rot6,
            force_damping=cmd.force_damping,
        )


@dataclass(frozen=True)
class Linearisation:
    """The law at one state: task tendon i pulls with k_i (target_i - rows_i q) - d_i rows_i dq
    + feed_i, the nullspace one with k_n (null_target - n q) - d_n n dq (see `torques`)."""

    rows: NDArray  # (6, 7) R6^T J
    stiffness: NDArray  # (6,) spring on each task row (0 where clipped or a force axis)
    damping: NDArray  # (6,)
    target: NDArray  # (6,) rows q + e: where each row's spring pulls to
    feed: NDArray  # (6,) clipped push + desired wrench
    null_dir: NDArray  # (7,) n
    null_target: float  # n q_home
    horizon: float  # s the linear form stays good at the current TCP speed (sim refreshes)


def linearise(
    jacobian: NDArray,
    q: NDArray,
    dq: NDArray,
    error: NDArray,
    setpoint: Setpoint,
    gains: Gains,
    relinearise_after: tuple[float, float],
    jmj: NDArray | None = None,
) -> Linearisation:
    """The law's linear form at state (q, dq).

    `jacobian` is the TCP's 6x7 (linear; angular, base frame), `error` the unclipped
    (position, rotation) error target minus current in the base frame, `jmj` J M^-1 J^T (6x6,
    needed only when the set-point has no damping). `relinearise_after` (m, rad) sets the
    horizon: how long until the TCP has moved that far or may reach the clip's boundary.
    """
    J = jacobian
    rot6 = setpoint.rot6
    rows = rot6.T @ J
    twist = J @ dq
    speeds = (float(np.linalg.norm(twist[:3])), float(np.linalg.norm(twist[3:])))
    horizon = min(cap / max(v, 1e-9) for cap, v in zip(relinearise_after, speeds, strict=True))

    # set-points, task frame, force axes removed. Where the error exceeds max_error the
    # clipped law K max_error e/|e| is a constant force: stiffness off, feed-forward on,
    # until the TCP can have reached the clip boundary.
    sel = setpoint.force_select
    e = rot6.T @ error
    imp = 1.0 - sel
    e *= imp
    k = setpoint.stiffness * imp
    k_spring = k.copy()
    push = np.zeros(6)
    for part, cap, v in zip((slice(0, 3), slice(3, 6)), gains.max_error, speeds, strict=True):
        n = float(np.linalg.norm(e[part]))
        if n > cap:
            push[part] = k[part] * e[part] * (cap / n)
            k_spring[part] = 0.0
            horizon = min(horizon, (n - cap) / max(v, 1e-9))
    target = rows @ q + e

    # damping: critical for the stiffness (even where clipped) or given; extra on force axes
    if setpoint.damping is None:
        if jmj is None:
            raise ValueError("critical damping needs jmj = J M^-1 J^T")
        lam = np.linalg.inv(jmj + LAMBDA_EPS * np.eye(6))
        lam_task = np.clip(np.diag(rot6.T @ lam @ rot6), MIN_TASK_INERTIA, None)
        damp = 2.0 * np.sqrt(k * lam_task)
    else:
        damp = setpoint.damping * imp
    force_damping = (
        gains.force_damping if setpoint.force_damping is None else setpoint.force_damping
    )
    damp = damp + sel * np.asarray(force_damping)
    feed = push + sel * setpoint.wrench

    # posture in the nullspace of J
    # N = I - J^T (J J^T)^-1 J = n n^T (rank 1): n is its largest column, normalised
    N = np.eye(N_ARM) - J.T @ np.linalg.solve(J @ J.T + NULLSPACE_EPS * np.eye(6), J)
    i = int(np.argmax(np.diag(N)))
    n_vec = N[:, i] / math.sqrt(N[i, i])
    return Linearisation(
        rows=rows,
        stiffness=k_spring,
        damping=damp,
        target=target,
        feed=feed,
        null_dir=n_vec,
        null_target=float(n_vec @ gains.q_home),
        horizon=horizon,
    )


def torques(
    lin: Linearisation,
    q: NDArray,
    dq: NDArray,
    gains: Gains,
    bias: NDArray,
    tau_max: NDArray,
) -> NDArray:
    """The joint torques (7,) of the linear form at (q, dq), plus `bias`, clamped to +-tau_max
    (what the sim's actuators and joints' actuatorfrcrange compute every step)."""
    task = lin.stiffness * (lin.target - lin.rows @ q) - lin.damping * (lin.rows @ dq) + lin.feed
    null = gains.nullspace_stiffness * (lin.null_target - lin.null_dir @ q)
    null -= gains.nullspace_damping * (lin.null_dir @ dq)
    tau = lin.rows.T @ task + lin.null_dir * null + bias
    return np.clip(tau, -tau_max, tau_max)


def impedance_torques(
    jacobian: NDArray,
    q: NDArray,
    dq: NDArray,
    error: NDArray,
    setpoint: Setpoint,
    gains: Gains,
    bias: NDArray,
    tau_max: NDArray,
    jmj: NDArray | None = None,
) -> NDArray:
    """The law's torques at (q, dq), linearised there (the FR3 backend's 1 kHz call)."""
    lin = linearise(jacobian, q, dq, error, setpoint, gains, (math.inf, math.inf), jmj)
    return torques(lin, q, dq, gains, bias, tau_max)


def pose_error(target: Pose, current: Pose) -> NDArray:
    """(target.p - current.p, rotation vector from current to target), base frame."""
    return np.concatenate([target.p - current.p, target.rotation_error(current)])
