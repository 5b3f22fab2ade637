"""Wrist F/T (tare, gravity of the hand, noise, low-pass) and the RGB-D cameras."""

from __future__ import annotations

import numpy as np
import pytest

from sim.sensors import FTConfig
from sim.sim_robot import SimRobot, SimRobotConfig
from skills.robot import CartesianCommand, Pose


@pytest.fixture(scope="module")
def robot() -> SimRobot:
    r = SimRobot(seed=0)
    yield r
    r.close()


@pytest.mark.parametrize(
    "rpy", [(np.pi, 0.0, 0.0), (np.pi, 0.6, 0.3), (np.pi / 2, 0.0, np.pi / 2), (2.4, -0.5, 1.0)]
)
def test_ft_reads_zero_in_free_space_in_any_orientation(robot: SimRobot, rpy: tuple) -> None:
    """Tared once at home; the hand's weight turns with it and must not show up."""
    robot.reset()
    robot.command(CartesianCommand(target=Pose.from_xyz_rpy([0.45, 0.05, 0.3], rpy)))
    robot.run_for(4.0)
    s = robot.state()
    assert s.ee_pose.distance(Pose.from_xyz_rpy([0.45, 0.05, 0.3], rpy))[1] < 0.03
    assert np.all(np.abs(s.wrench[:3]) < 0.05), s.wrench
    assert np.all(np.abs(s.wrench[3:]) < 0.005), s.wrench


def test_ft_sees_a_payload_until_tared() -> None:
    """A 0.5 kg load pulling the hand down: the robot holds it up, exerting +4.9 N in z on it
    (the reported wrench is what the robot exerts), until a tare zeroes it."""
    r = SimRobot(seed=0)
    hand = r.model.body("hand").id
    r.data.xfrc_applied[hand, 2] = -4.905  # a weight, applied at the hand's centre of mass
    r.run_for(1.0)
    assert r.state().wrench[2] == pytest.approx(4.905, abs=0.05)
    r.tare()
    r.run_for(0.2)
    assert abs(r.state().wrench[2]) < 0.02


def test_ft_noise_is_reduced_by_the_low_pass() -> None:
    raw = SimRobot(seed=1, config=SimRobotConfig(ft=FTConfig(force_noise=0.5)))
    filtered = SimRobot(
        seed=1, config=SimRobotConfig(ft=FTConfig(force_noise=0.5, lowpass_hz=20.0))
    )
    spread = {}
    for name, r in (("raw", raw), ("filtered", filtered)):
        fz = []
        for _ in range(60):
            r.step()
            fz.append(r.state().wrench[2])
        spread[name] = float(np.std(fz))
    assert spread["raw"] == pytest.approx(0.5, rel=0.3)
    # white noise through y += a (x - y), a = 1 - exp(-2 pi 20 Hz 1 ms): std x sqrt(a / (2 - a))
    a = 1.0 - np.exp(-2.0 * np.pi * 20.0 * 0.001)
    assert spread["filtered"] == pytest.approx(0.5 * np.sqrt(a / (2.0 - a)), rel=0.3)


def project(frame, point: np.ndarray) -> tuple[int, int, float]:
    """Pixel (u, v) and optical-axis depth of a base-frame point in `frame`."""
    pc = frame.camera_pose.inv().apply(point)
    uvw = frame.K @ pc
    return int(round(uvw[0] / uvw[2])), int(round(uvw[1] / uvw[2])), float(pc[2])


@pytest.mark.parametrize("camera", ["overview", "wrist"])
def test_depth_intrinsics_and_pose_agree_with_the_table(robot: SimRobot, camera: str) -> None:
    robot.reset()
    robot.command(CartesianCommand(target=Pose.from_xyz_rpy([0.5, 0.0, 0.3], [np.pi, 0, 0])))
    robot.run_for(2.0)
    frame = robot.capture(camera)
    h, w = frame.depth.shape
    assert frame.rgb.shape == (h, w, 3) and frame.rgb.dtype == np.uint8
    cfg = robot.config.wrist if camera == "wrist" else robot.config.overview
    assert (w, h) == (cfg.width, cfg.height)
    checked = 0
    for x in np.linspace(0.3, 0.85, 6):
        for y in np.linspace(-0.35, 0.35, 6):
            if np.hypot(x - 0.5, y) < 0.12:
                continue  # under the hand
            u, v, z = project(frame, np.array([x, y, 0.0]))
            if 2 <= u < w - 2 and 2 <= v < h - 2 and z > 0:
                # back-project that pixel with its depth: it must land on the table top
                ray = np.linalg.solve(frame.K, [u, v, 1.0])
                point = frame.camera_pose.apply(frame.depth[v, u] * ray)
                assert abs(point[2]) < 1.5e-3, (x, y, point)
                assert np.linalg.norm(point[:2] - [x, y]) < 0.01 * z  # within a pixel or two
                checked += 1
    assert checked >= 8
    # the table is tan, the floor grey: colour at a table point confirms pose and K again
    u, v, _ = project(frame, np.array([0.7, 0.25, 0.0]))
    r, g, b = frame.rgb[v, u].astype(int)
    assert r > b + 30


def test_wrist_camera_looks_along_the_fingers(robot: SimRobot) -> None:
    robot.reset()
    s = robot.state()
    pose = robot.capture("wrist").camera_pose
    # optical axis (camera z) roughly along the TCP z axis (approach direction)
    assert pose.rotation[:, 2] @ s.ee_pose.rotation[:, 2] > 0.9
    assert 0.05 < pose.distance(s.ee_pose)[0] < 0.15


def test_overview_camera_sees_the_whole_table_region(robot: SimRobot) -> None:
    """The contract's table region x in [0.25, 0.85], y in [-0.4, 0.4] lies inside the image."""
    frame = robot.capture("overview")
    h, w = frame.depth.shape
    for x in (0.25, 0.85):
        for y in (-0.4, 0.4):
            u, v, z = project(frame, np.array([x, y, 0.0]))
            assert z > 0 and 0 <= u < w and 0 <= v < h, (x, y, u, v)
            assert frame.depth[v, u] == pytest.approx(z, abs=0.01)  # visible, not occluded
