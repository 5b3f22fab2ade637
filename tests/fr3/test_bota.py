"""The Bota F/T reader (fr3/bota.py): bota-driver's own simulated sensor (its `Bota_Dummy`
interface, `port: dummy`) streams through the reader's thread; absent ports and a sensor of
another serial are named; a stream that stops reads NaN and says it is stale, and the FR3
backend stops on it naming why. The frame change is checked on loads worked out by hand."""

from __future__ import annotations

import time
from collections.abc import Iterator

import numpy as np
import pytest

from fr3.bota import DUMMY, BotaFT, hand_weight, tcp_wrench, weight_load
from fr3.connection import DeviceUnavailable
from fr3.model import in_flange
from fr3.robot import FR3Robot
from fr3.standin import StandinArm, StandinHand, Torques
from sim.sim_robot import SimRobot
from skills.robot import Pose

DUMMY_SERIAL = "SN000001"  # what bota-driver's simulated sensor reports
# the flange pointing straight down, as in the cell's approach poses
DOWN = Pose.from_xyz_rpy((0.45, 0.05, 0.35), (np.pi, 0.0, 0.4))


@pytest.fixture
def ft() -> Iterator[BotaFT]:
    sensor = BotaFT.open(DUMMY_SERIAL, DUMMY)
    yield sensor
    sensor.close()


def test_a_press_and_a_push_at_the_fingertips_read_as_the_robot_exerts_them() -> None:
    """skills/robot.py's convention: pressing down on a table reads fz < 0; a sideways force
    at the TCP carries no torque there (the sensor sees it 10 cm up, as a moment)."""
    sensor = DOWN @ in_flange("ft_sensor")
    tcp = DOWN.apply(in_flange("tcp").p)
    R = sensor.rotation
    # the table pushes the fingers up with 10 N: that load reaches the sensor through the hand
    press = np.concatenate([R.T @ [0.0, 0.0, 10.0], np.zeros(3)])
    np.testing.assert_allclose(tcp_wrench(press, sensor, tcp), [0, 0, -10, 0, 0, 0], atol=1e-9)
    # friction pushes the fingertips along +x with 5 N: at the sensor, that and its moment
    f = np.array([5.0, 0.0, 0.0])
    moment = np.cross(tcp - sensor.p, f)
    push = np.concatenate([R.T @ f, R.T @ moment])
    np.testing.assert_allclose(tcp_wrench(push, sensor, tcp), [-5, 0, 0, 0, 0, 0], atol=1e-9)


def test_the_hands_weight_is_removed_in_any_orientation() -> None:
    mass, com = hand_weight()
    assert 0.7 < mass < 1.5 and 0.0 < com[2] < 0.1  # the hand and fingers, below the sensor
    for flange in (DOWN, Pose.from_xyz_rpy((0.4, 0.0, 0.4), (2.4, 0.5, -0.3))):
        R = (flange @ in_flange("ft_sensor")).rotation
        load = weight_load(mass, com, R)
        np.testing.assert_allclose(R @ load[:3], [0, 0, -mass * 9.81], atol=1e-9)
        lever = R @ com  # its moment about the sensor: the weight at the centre of mass
        np.testing.assert_allclose(R @ load[3:], np.cross(lever, [0, 0, -mass * 9.81]), atol=1e-9)


def test_the_simulated_sensor_streams_fresh_tared_readings(ft: BotaFT) -> None:
    health = ft.health()
    assert health["temperature"] == pytest.approx(25.0) and health["flags"] == ()
    assert 1.0 < health["period_ms"] < 10.0 and health["age_ms"] < 20.0
    ft.tare(DOWN)
    time.sleep(0.1)
    first = ft.latest()
    readings = []
    for _ in range(10):  # over 50 ms, as the tare itself averages: one frame's torque
        readings.append(ft.wrench(DOWN))  # exceeds 0.1 Nm in ~1 % of frames
        time.sleep(0.005)
    w = np.mean(readings, axis=0)
    assert ft.problem is None
    # noise about the tare; untared, the simulated sensor reads ~5 N and 0.44 Nm here
    assert np.linalg.norm(w[:3]) < 1.0 and np.linalg.norm(w[3:]) < 0.1
    time.sleep(0.05)
    later = ft.latest()
    assert first is not None and later is not None and later.timestamp != first.timestamp


def test_a_stream_that_stops_reads_nan_and_says_it_is_stale(ft: BotaFT) -> None:
    assert np.all(np.isfinite(ft.wrench(DOWN)))
    ft.driver.deactivate()  # the stream ends under the reader, as when a cable comes loose
    time.sleep(ft.stale_after_s + 0.05)
    assert np.all(np.isnan(ft.wrench(DOWN)))
    assert ft.problem is not None
    assert ft.problem.startswith(f"the F/T sensor {DUMMY_SERIAL} at dummy: stale, no new frame")


def test_the_backend_stops_on_a_stale_reading_and_names_it() -> None:
    sim = SimRobot(seed=0)
    ft = BotaFT.open(DUMMY_SERIAL, DUMMY)
    arm = StandinArm(sim)
    robot = FR3Robot(arm, StandinHand(arm), Torques, ft=ft, lockstep=True).start()
    try:
        robot.tare()
        robot.step()
        assert np.linalg.norm(robot.state().wrench[:3]) < 1.0 and robot.fault is None
        ft.driver.deactivate()
        time.sleep(ft.stale_after_s + 0.05)
        assert np.all(np.isnan(robot.state().wrench))
        assert robot.fault is not None and robot.fault.limit == "sensor_not_finite"
        assert "stale, no new frame" in robot.fault.detail
    finally:
        robot.close()
        sim.close()
    assert np.all(np.isnan(ft.wrench(DOWN)))  # closed with the backend
    assert ft.problem == f"the F/T sensor {DUMMY_SERIAL} at dummy: closed"


def test_absent_ports_and_another_sensor_are_named() -> None:
    with pytest.raises(DeviceUnavailable) as err:
        BotaFT.open("SN000853", "/dev/ttyUSB9")
    assert str(err.value) == (
        "the F/T sensor SN000853 at /dev/ttyUSB9: /dev/ttyUSB9 cannot be opened; "
        "Device not found, check if the device is connected properly"
    )
    with pytest.raises(DeviceUnavailable, match=r"^the F/T sensor SN000853 at 127\.0\.0\.9: "):
        BotaFT.open("SN000853", "127.0.0.9")  # an Ethernet sensor's address: refused
    with pytest.raises(DeviceUnavailable) as err:
        BotaFT.open("SN000853", DUMMY)
    assert str(err.value).endswith(
        "the sensor there is BFT-DUMMY-DUMMY-DUMMY SN000001, not SN000853"
    )
