"""The oracle adapter: its error statistics match the stated noise model; masks come from the
segmentation render of the right camera."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from sim.scenes import make_scene
from sim.sim_robot import SimRobot
from skills.perception.oracle import OracleAdapter, OracleNoise
from skills.perception.types import Mask, PoseEstimator, Segmenter
from skills.robot import Pose

OBJECTS = {"red lego brick": "brick", "blue lego brick": "base_brick"}
DRAWS = 4000


@pytest.fixture(scope="module")
def robot() -> Iterator[SimRobot]:
    r = SimRobot(make_scene("lego_stack"), seed=3)  # brick in both views
    yield r
    r.close()


def _errors(robot: SimRobot, noise: dict, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(translation errors mm, rotation-vector errors deg), DRAWS x 3, base frame."""
    oracle = OracleAdapter(robot.ground_truth, noise, seed, OBJECTS)
    truth = robot.ground_truth.object_pose("brick")
    mask = Mask.from_bool(np.ones((4, 4), dtype=bool), 1.0, "red lego brick")
    frame = robot.capture("wrist")
    dp, dr = [], []
    for _ in range(DRAWS):
        est = oracle.estimate(frame, mask, None)
        dp.append((est.pose.p - truth.p) * 1e3)
        dr.append(np.degrees(est.pose.rotation_error(truth)))
    return np.array(dp), np.array(dr)


def test_implements_both_protocols(robot: SimRobot) -> None:
    oracle = OracleAdapter(robot.ground_truth, None, 0, OBJECTS)
    assert isinstance(oracle, Segmenter) and isinstance(oracle, PoseEstimator)


def test_zero_noise_gives_the_true_pose(robot: SimRobot) -> None:
    dp, dr = _errors(robot, {"trans_mm": 0.0, "rot_deg": 0.0})
    assert np.abs(dp).max() < 1e-9 and np.abs(dr).max() < 1e-9


def test_gaussian_error_has_the_stated_spread(robot: SimRobot) -> None:
    dp, dr = _errors(robot, {"distribution": "gaussian", "trans_mm": 2.0, "rot_deg": 3.0})
    # standard error of a std estimate from 4000 draws is ~1.1 %: 5 % is a wide margin
    np.testing.assert_allclose(dp.std(axis=0), 2.0, rtol=0.05)
    np.testing.assert_allclose(dr.std(axis=0), 3.0, rtol=0.05)
    assert np.abs(dp.mean(axis=0)).max() < 0.15 and np.abs(dr.mean(axis=0)).max() < 0.2


def test_uniform_error_is_bounded_with_the_uniform_spread(robot: SimRobot) -> None:
    dp, dr = _errors(robot, {"distribution": "uniform", "trans_mm": 6.0, "rot_deg": 6.0})
    assert np.abs(dp).max() <= 6.0 + 1e-9 and np.abs(dr).max() <= 6.0 + 1e-6
    np.testing.assert_allclose(dp.std(axis=0), 6.0 / np.sqrt(3.0), rtol=0.05)
    assert np.abs(dp).max() > 5.9  # the whole interval is used


def test_planar_noise_moves_x_y_and_yaw_only(robot: SimRobot) -> None:
    noise = {"distribution": "uniform", "trans_mm": 6.0, "rot_deg": 3.0, "axes": "planar"}
    dp, dr = _errors(robot, noise)
    assert np.abs(dp[:, 2]).max() < 1e-9  # not lifted
    assert np.abs(dr[:, :2]).max() < 1e-6  # not tilted (rotation vector about z only)
    np.testing.assert_allclose(dp[:, :2].std(axis=0), 6.0 / np.sqrt(3.0), rtol=0.05)
    np.testing.assert_allclose(dr[:, 2].std(), 3.0 / np.sqrt(3.0), rtol=0.05)


def test_bias_shifts_the_mean(robot: SimRobot) -> None:
    noise = {"trans_mm": 1.0, "rot_deg": 1.0, "bias_mm": [3.0, -2.0, 0.5], "bias_deg": 4.0}
    dp, dr = _errors(robot, noise)
    np.testing.assert_allclose(dp.mean(axis=0), [3.0, -2.0, 0.5], atol=0.1)
    np.testing.assert_allclose(dr.mean(axis=0), [4.0, 4.0, 4.0], atol=0.1)
    planar = {**noise, "axes": "planar"}  # a bias in the plane too: a yaw bias, no tilt or lift
    dp, dr = _errors(robot, planar)
    np.testing.assert_allclose(dp.mean(axis=0), [3.0, -2.0, 0.0], atol=0.1)
    np.testing.assert_allclose(dr.mean(axis=0), [0.0, 0.0, 4.0], atol=0.1)


def test_same_seed_same_draws_and_the_report_states_the_noise(robot: SimRobot) -> None:
    a, _ = _errors(robot, {"trans_mm": 2.0}, seed=7)
    b, _ = _errors(robot, {"trans_mm": 2.0}, seed=7)
    c, _ = _errors(robot, {"trans_mm": 2.0}, seed=8)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    oracle = OracleAdapter(robot.ground_truth, OracleNoise(trans_mm=2.0, rot_deg=2.0), 0, OBJECTS)
    mask = Mask.from_bool(np.ones((4, 4), dtype=bool), 1.0, "red lego brick")
    est = oracle.estimate(robot.capture("wrist"), mask, None)
    assert est.accepted and "gaussian 2.0 mm / 2.0 deg" in est.reason


def _pixel(frame_pose: Pose, K: np.ndarray, point: np.ndarray) -> tuple[float, float]:
    x = frame_pose.inv().apply(point)
    return K[0, 0] * x[0] / x[2] + K[0, 2], K[1, 1] * x[1] / x[2] + K[1, 2]


@pytest.mark.parametrize("camera", ["overview", "wrist"])
def test_mask_covers_the_projected_object_of_that_camera(robot: SimRobot, camera: str) -> None:
    oracle = OracleAdapter(robot.ground_truth, None, 0, OBJECTS)
    frame = robot.capture(camera)
    masks = oracle.segment(frame.rgb, "red lego brick")
    assert len(masks) == 1 and masks[0].label == "red lego brick"
    centre = robot.ground_truth.object_pose("brick").apply([0.0, 0.0, 0.005])
    u, v = _pixel(frame.camera_pose, frame.K, centre)
    x0, y0, x1, y1 = masks[0].bbox
    assert x0 - 1 <= u <= x1 and y0 - 1 <= v <= y1
    # the masked pixels are the red brick's: red dominates in the colour image
    r, g, b = frame.rgb[masks[0].mask].mean(axis=0)
    assert r > 2 * g and r > 2 * b
    oracle.close()


def test_unknown_prompt_and_body_are_errors(robot: SimRobot) -> None:
    with pytest.raises(KeyError, match="no body 'ghost'"):
        OracleAdapter(robot.ground_truth, None, 0, {"ghost": "ghost"})
    oracle = OracleAdapter(robot.ground_truth, None, 0, OBJECTS)
    with pytest.raises(KeyError, match="known: "):
        oracle.segment(robot.capture("wrist").rgb, "green plate")
