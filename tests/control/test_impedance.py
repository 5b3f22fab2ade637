"""The one impedance law (control/impedance.py): the torques the FR3 backend computes from it
are the torques the simulated cell's MuJoCo actuators apply, for the same inputs."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from control.impedance import Setpoint, impedance_torques, linearise, torques
from sim.controller import ARM_JOINTS
from sim.sim_robot import SimRobot
from skills.robot import CartesianCommand, Pose

TAU_MAX = np.array([87.0] * 4 + [12.0] * 3)


@pytest.fixture(scope="module")
def robot() -> SimRobot:
    return SimRobot(seed=0)


def commands(home: Pose) -> list[CartesianCommand]:
    """Inside the clip, beyond it (0.3 m), a force axis in a tilted frame, given damping."""
    return [
        CartesianCommand(target=Pose(home.p + [0.02, -0.01, -0.03], home.q)),
        CartesianCommand(target=Pose(home.p + [0.1, -0.25, -0.1], home.q)),
        CartesianCommand(
            target=Pose(home.p + [0.0, 0.01, -0.05], home.q),
            force_axes=(2, 5),
            wrench=np.array([0.0, 0.0, -8.0, 0.0, 0.0, 0.3]),
            task_frame=Pose.from_xyz_rpy([0, 0, 0], [0.2, -0.1, 0.5]),
        ),
        CartesianCommand(
            target=Pose(home.p, Pose.from_xyz_rpy([0, 0, 0], [0.0, 0.3, 0.0]).q),
            damping=np.array([50.0] * 3 + [3.0] * 3),
            stiffness=np.array([2500.0] * 3 + [200.0] * 3),
        ),
    ]


def test_law_torques_equal_the_sims_actuator_torques(robot: SimRobot) -> None:
    m, d = robot.model, robot.data
    dofs = [m.joint(j).dofadr[0] for j in ARM_JOINTS]
    ctl = robot._controller
    gains = ctl.config.gains()
    for cmd in commands(robot.state().ee_pose):
        robot.command(cmd)
        for _ in range(3):  # moving: dq, Coriolis and the damping all act
            robot.step()
            robot.state()  # mj_forward-fresh data, as relinearise needs
            ctl.relinearise()
            mujoco.mj_forward(m, d)  # the actuators' torques for the law just set
            jac = np.zeros((6, m.nv))
            mujoco.mj_jacSite(m, d, jac[:3], jac[3:], m.site("tcp").id)
            minv_jt = np.zeros((6, m.nv))
            mujoco.mj_solveM(m, d, minv_jt, jac)
            q, dq = d.qpos[dofs].copy(), d.qvel[dofs].copy()
            coriolis = np.clip(d.qfrc_bias[dofs] - d.qfrc_gravcomp[dofs], -TAU_MAX, TAU_MAX)
            bias = coriolis + d.qfrc_gravcomp[dofs]  # the sim's plant: gravity through the joints
            tau = impedance_torques(
                jac[:, dofs], q, dq, ctl.error(), Setpoint.of(cmd), gains, bias, TAU_MAX,
                jac @ minv_jt.T,
            )  # fmt: skip
            np.testing.assert_allclose(tau, d.qfrc_actuator[dofs], rtol=1e-9, atol=1e-9)
            assert np.abs(tau - bias).max() > 0.1  # the law itself acts, not only the bias


def test_linear_form_is_the_law_linearised_at_its_own_state() -> None:
    """Evaluated where it was linearised, the linear form's spring term is K e exactly: the
    FR3's every-cycle call and the sim's refreshed one agree at each refresh."""
    rng = np.random.default_rng(0)
    J = rng.normal(size=(6, 7))
    q, dq = rng.normal(size=7), rng.normal(size=7) * 0.1
    error = np.array([0.01, -0.02, 0.005, 0.02, 0.0, -0.01])
    sp = Setpoint.of(CartesianCommand(target=Pose(), damping=np.ones(6)))
    from control.impedance import ControllerConfig

    gains = ControllerConfig().gains()
    lin = linearise(J, q, dq, error, sp, gains, (np.inf, np.inf))
    zero = np.zeros(7)
    tau = torques(lin, q, np.zeros(7), gains, zero, np.full(7, np.inf))
    posture = lin.null_dir * gains.nullspace_stiffness * (lin.null_target - lin.null_dir @ q)
    np.testing.assert_allclose(tau - posture, J.T @ (sp.stiffness * error), rtol=1e-12)
