"""The hybrid force-position Cartesian impedance law (control/impedance.py) in MuJoCo, every 1 ms.

How it runs (the reason: a Python law per step cost ~2/3 of mj_step's throughput). The law's
linear form (`control.impedance.linearise`) is evaluated by MuJoCo itself, in C, at every
physics step, as actuators on seven fixed tendons: six whose coefficients are the rows of
R6^T J (their length is the task-frame TCP displacement, to first order) and one along the
nullspace direction n. Each is a `general` actuator with force ctrl - K L - D dL/dt, so
stiffness and damping act on the current joint state every 1 ms (and the damping is
integrated implicitly by implicitfast): exactly `control.impedance.torques` of the linear
form. Gravity is compensated every step by MuJoCo's gravcomp routed through the actuators (so
it counts towards tau_max, the joints' actuatorfrcrange in fr3.xml), as the FR3 compensates
its own.

Once per control period (15 Hz), and again whenever the TCP has moved 2 mm / 0.02 rad since
the last time or may have reached the error clip's boundary (`relinearise`): the Jacobian rows
and n (the kinematic linearisation), Lambda, the error and thus the set-points, and the
Coriolis feed-forward c(q, dq) on the joint motors. Inside the clip the TCP pose is
J-linearised between refreshes. At rest and in contact phases (2 cm/s) that is one refresh per
period; the trajectory stays within 1 mm of the law re-linearised at every step
(test_sim_robot_control).
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from control.impedance import N_ARM, ControllerConfig, Setpoint, linearise, pose_error
from skills.robot import CartesianCommand, Pose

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
        self._gains = self.config.gains()
        self._cmd: CartesianCommand | None = None
        self._setpoint: Setpoint | None = None

    def release(self) -> None:
        """Switch the law's actuators off and the motors to zero: the arm then moves by what
        its motors are given (the stand-in plant, fr3/standin.py) and gravcomp alone; the next
        `relinearise` switches the law back on."""
        acts = [*self._task_act, self._null_act]
        self.model.actuator_biasprm[acts, 1:3] = 0.0
        self.data.ctrl[acts] = 0.0
        self.data.ctrl[self._motors] = 0.0

    @property
    def motors(self) -> NDArray:
        """The arm's joint motors' actuator ids (joint order)."""
        return self._motors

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
        self._setpoint = Setpoint.of(cmd)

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
        sp = self._setpoint
        if sp is None:
            raise RuntimeError("no command set")
        m, d, cfg, gains = self.model, self.data, self.config, self._gains
        mujoco.mj_jacSite(m, d, self._jac[:3], self._jac[3:], self._site)
        J = self._jac[:, self._dofs]
        jmj = None
        if sp.damping is None:
            mujoco.mj_solveM(m, d, self._minv_jt, self._jac)
            jmj = self._jac @ self._minv_jt.T
        q = d.qpos[self._qadr]
        dq = d.qvel[self._dofs]
        lin = linearise(J, q, dq, self.error(), sp, gains, cfg.relinearise_after, jmj)

        acts = self._task_act
        m.wrap_prm[self._task_wraps] = lin.rows.ravel()
        m.actuator_biasprm[acts, 1] = -lin.stiffness
        m.actuator_biasprm[acts, 2] = -lin.damping
        d.ctrl[acts] = lin.stiffness * lin.target + lin.feed
        m.wrap_prm[self._null_wrap] = lin.null_dir
        m.actuator_biasprm[self._null_act, 1] = -gains.nullspace_stiffness
        m.actuator_biasprm[self._null_act, 2] = -gains.nullspace_damping
        d.ctrl[self._null_act] = gains.nullspace_stiffness * lin.null_target

        # Coriolis and centrifugal feed-forward (gravity is MuJoCo's gravcomp, every step)
        d.ctrl[self._motors] = d.qfrc_bias[self._dofs] - d.qfrc_gravcomp[self._dofs]
        return max(1, min(int(lin.horizon / m.opt.timestep), 1_000_000))
