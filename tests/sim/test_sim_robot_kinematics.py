"""The pinocchio model from fr3.xml agrees with what MuJoCo simulates, and with the DH table."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.cell import FR3_XML
from sim.kinematics import Fr3Kinematics

# Modified DH of the Panda/FR3 (the two share it), flange 0.107 m, TCP 0.1034 m beyond it
DH_A = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
DH_D = [0.333, 0, 0.316, 0, 0.384, 0, 0]
DH_ALPHA = [0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2]


def dh_tcp(q: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    for a, d, al, th in zip(DH_A, DH_D, DH_ALPHA, q, strict=True):
        ca, sa, ct, st = np.cos(al), np.sin(al), np.cos(th), np.sin(th)
        T = T @ np.array(
            [
                [ct, -st, 0, a],
                [st * ca, ct * ca, -sa, -sa * d],
                [st * sa, ct * sa, ca, ca * d],
                [0, 0, 0, 1],
            ]
        )
    flange = np.eye(4)
    flange[2, 3] = 0.107
    return T @ flange @ np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1034], [0, 0, 0, 1]])


@pytest.fixture(scope="module")
def mj() -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = mujoco.MjModel.from_xml_path(str(FR3_XML))
    return m, mujoco.MjData(m)


def configurations(m: mujoco.MjModel, n: int = 10) -> np.ndarray:
    rng = np.random.default_rng(7)
    return rng.uniform(m.jnt_range[:7, 0], m.jnt_range[:7, 1], size=(n, 7))


def test_pinocchio_fk_and_jacobian_match_mujoco(mj: tuple) -> None:
    m, d = mj
    kin = Fr3Kinematics()
    site = m.site("tcp").id
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for q in configurations(m):
        d.qpos[:7] = q
        d.qpos[7:9] = 0.04
        mujoco.mj_forward(m, d)
        pose = kin.pose(q)
        np.testing.assert_allclose(pose.p, d.site_xpos[site], atol=1e-12)
        np.testing.assert_allclose(pose.rotation, d.site_xmat[site].reshape(3, 3), atol=1e-12)
        mujoco.mj_jacSite(m, d, jacp, jacr, site)
        np.testing.assert_allclose(kin.jacobian(q), np.vstack([jacp, jacr])[:, :7], atol=1e-12)


def test_mujoco_model_follows_the_dh_table(mj: tuple) -> None:
    m, d = mj
    site = m.site("tcp").id
    for q in configurations(m):
        d.qpos[:7] = q
        mujoco.mj_kinematics(m, d)
        T = dh_tcp(q)
        np.testing.assert_allclose(d.site_xpos[site], T[:3, 3], atol=1e-12)
        # the hand is turned -pi/4 about the flange z axis
        R_hand = T[:3, :3] @ np.array(
            [
                [np.cos(-np.pi / 4), -np.sin(-np.pi / 4), 0],
                [np.sin(-np.pi / 4), np.cos(-np.pi / 4), 0],
                [0, 0, 1],
            ]
        )
        np.testing.assert_allclose(d.site_xmat[site].reshape(3, 3), R_hand, atol=1e-12)


def test_masses_and_limits_are_the_fr3s(mj: tuple) -> None:
    m, _ = mj
    masses = [m.body(f"link{i}").mass[0] for i in range(8)]
    np.testing.assert_allclose(
        masses, [2.3966, 2.9275, 2.9355, 2.2449, 2.6156, 2.3271, 1.8170, 0.6271]
    )
    np.testing.assert_allclose(
        m.jnt_range[:7, 1], [2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159]
    )
    np.testing.assert_allclose(m.jnt_actfrcrange[:7, 1], [87.0] * 4 + [12.0] * 3)


def test_pinocchio_mass_matrix_matches_mujoco(mj: tuple) -> None:
    import pinocchio as pin

    m, d = mj
    kin = Fr3Kinematics()
    M = np.zeros((m.nv, m.nv))
    for q in configurations(m, 3):
        qf = np.concatenate([q, [0.02, 0.02]])
        d.qpos[:] = qf
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, M, d.qM) if hasattr(d, "qM") else mujoco.mj_fullM(m, d, M)
        Mp = pin.crba(kin.model, kin.data, qf)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        np.testing.assert_allclose(Mp, M, atol=1e-10)
