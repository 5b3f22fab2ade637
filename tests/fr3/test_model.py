"""The FR3 backend's model terms (pinocchio, fr3/model.py) are the simulated cell's (MuJoCo,
the same fr3.xml): the law gets the same inputs on the robot as in the sim."""

from __future__ import annotations

import mujoco
import numpy as np

from fr3.model import Fr3Model
from sim.sim_robot import SimRobot


def test_tcp_jacobian_inertia_and_coriolis_match_mujoco() -> None:
    sim = SimRobot(seed=0)
    m, d = sim.model, sim.data
    model = Fr3Model()
    rng = np.random.default_rng(1)
    for _ in range(3):
        q = d.qpos[:7] + rng.uniform(-0.3, 0.3, 7)
        dq = rng.uniform(-0.5, 0.5, 7)
        d.qpos[:7], d.qvel[:] = q, 0.0
        d.qvel[:7] = dq
        mujoco.mj_forward(m, d)
        width = sim._gripper_width()
        terms = model.terms(q, dq, width)
        site = m.site("tcp").id
        assert np.abs(terms.tcp.p - d.site_xpos[site]).max() < 1e-9
        np.testing.assert_allclose(terms.tcp.rotation.ravel(), d.site_xmat[site], atol=1e-9)
        jac = np.zeros((6, m.nv))
        mujoco.mj_jacSite(m, d, jac[:3], jac[3:], site)
        np.testing.assert_allclose(terms.jacobian, jac[:, :7], atol=1e-9)
        minv_jt = np.zeros((6, m.nv))
        mujoco.mj_solveM(m, d, minv_jt, jac)
        np.testing.assert_allclose(terms.jmj, jac @ minv_jt.T, rtol=1e-8, atol=1e-9)
        coriolis = d.qfrc_bias[:7] - d.qfrc_gravcomp[:7]
        np.testing.assert_allclose(terms.coriolis, coriolis, atol=1e-9)
    sim.close()
