"""Each fault type is actually injected: seen in the robot's state, its frames, the perception
output or the simulator's ground truth, and logged; on the real lego_stack cell."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from skills_cell import task

from crux.evaluation.perception_faults import FaultyPerception
from crux.sim_cell import SimCell, build_cell
from crux.task import parse_task
from crux.yaml_source import deep_merge
from skills.perception.oracle import OracleAdapter
from skills.perception.types import Mask
from skills.robot import CartesianCommand, Pose
from skills.safety import envelope_of

OBJECTS = {"red lego brick": "brick", "blue lego brick": "base_brick"}
NOW = {"phase": "start", "delay": [0.0, 0.0]}


@pytest.fixture
def cells() -> Iterator[list[SimCell]]:
    made: list[SimCell] = []
    yield made
    for cell in made:
        cell.sim.close()


def _cell(cells: list[SimCell], *faults: dict[str, Any], seed: int = 0) -> SimCell:
    data, _ = task("lego_stack")
    cell = build_cell(deep_merge(data, {"faults": list(faults)}), seed, fault_seed=seed)
    cells.append(cell)
    return cell


def _kinds(cell: SimCell) -> list[str]:
    assert cell.injector is not None
    return [e.kind for e in cell.injector.events]


def test_an_ft_spike_adds_its_force_for_its_duration(cells: list[SimCell]) -> None:
    cell = _cell(cells, {"type": "ft_spike", "force": 120.0, "duration": 0.2, **NOW})
    cell.robot.step()
    seen, true = cell.robot.state().wrench, cell.sim.state().wrench
    assert np.linalg.norm(seen[:3] - true[:3]) == pytest.approx(120.0)
    assert envelope_of(cell.robot).stop is None  # 120 N is inside lego_stack's 200 N
    for _ in range(4):  # 0.27 s later it is over
        cell.robot.step()
    assert np.allclose(cell.robot.state().wrench, cell.sim.state().wrench)
    assert _kinds(cell) == ["ft_spike"]


def test_a_spike_over_the_limit_is_a_safety_stop(cells: list[SimCell]) -> None:
    cell = _cell(cells, {"type": "ft_spike", "force": 500.0, **NOW})
    cell.robot.step()
    stop = envelope_of(cell.robot).stop
    assert stop is not None and stop.limit == "force" and stop.value == pytest.approx(500, abs=1)


def test_bias_drift_grows_at_its_rate_and_a_tare_removes_it(cells: list[SimCell]) -> None:
    cell = _cell(cells, {"type": "ft_bias_drift", "rate": 10.0, **NOW})
    for _ in range(16):  # fires after the first period, then 1 s of drift
        cell.robot.step()
    gap = np.linalg.norm(cell.robot.state().wrench[:3] - cell.sim.state().wrench[:3])
    assert gap == pytest.approx(10.0, rel=0.01)
    cell.robot.tare()
    gap = np.linalg.norm(cell.robot.state().wrench[:3] - cell.sim.state().wrench[:3])
    assert gap < 1e-9


def test_a_nan_dropout_stops_the_robot_on_the_sensor(cells: list[SimCell]) -> None:
    cell = _cell(cells, {"type": "ft_dropout", "mode": "nan", **NOW})
    cell.robot.step()
    assert np.isnan(cell.robot.state().wrench).all()
    stop = envelope_of(cell.robot).stop
    assert stop is not None and stop.limit == "sensor_not_finite"


def test_a_stale_dropout_repeats_one_reading_while_the_truth_changes(cells: list[SimCell]) -> None:
    cell = _cell(cells, {"type": "ft_dropout", "mode": "stale", "duration": 1.0, **NOW})
    cell.robot.step()
    s = cell.robot.state()
    cell.robot.command(CartesianCommand(target=Pose(s.ee_pose.p + [0.0, 0.0, 0.02], s.ee_pose.q)))
    seen, true = [], []
    for _ in range(10):
        cell.robot.step()
        seen.append(cell.robot.state().wrench)
        true.append(cell.sim.state().wrench)
    assert all(np.array_equal(w, seen[0]) for w in seen)
    assert np.ptp(np.array(true)[:, :3], axis=0).max() > 0.1  # the lift's inertia shows
    assert envelope_of(cell.robot).stop is None  # stale readings look healthy: unseen


def test_camera_dropouts_deliver_empty_frames_that_perception_finds_nothing_in(
    cells: list[SimCell],
) -> None:
    cell = _cell(cells, {"type": "camera_dropout", "probability": 1.0, "count": 1})
    empty, full = cell.robot.capture("wrist"), cell.robot.capture("wrist")
    assert not empty.rgb.any() and not empty.depth.any()
    assert full.rgb.any() and full.depth.any()
    oracle = OracleAdapter(cell.sim.ground_truth, None, 0, OBJECTS)
    faulty = FaultyPerception(oracle, oracle, [], 0, cell.injector.log)
    try:
        assert faulty.segment(empty.rgb, "red lego brick") == []
        assert oracle.segment(empty.rgb, "red lego brick") != []  # the oracle alone would see
    finally:
        oracle.close()
    assert _kinds(cell) == ["camera_dropout"]


@pytest.mark.parametrize("mode", ["no_mask", "rejected"])
def test_perception_dropouts_drop_the_mask_or_reject_the_estimate(
    cells: list[SimCell], mode: str
) -> None:
    cell = _cell(cells)
    fault = {"type": "perception_dropout", "mode": mode, "probability": 1.0, "count": 1}
    spec = parse_task(deep_merge(task("lego_stack")[0], {"faults": [fault]}))
    oracle = OracleAdapter(cell.sim.ground_truth, None, 0, OBJECTS)
    log: list[tuple[str, str]] = []
    faulty = FaultyPerception(oracle, oracle, spec.faults, 0, lambda k, d: log.append((k, d)))
    frame = cell.robot.capture("wrist")
    mask = Mask.from_bool(np.ones((4, 4), dtype=bool), 1.0, "red lego brick")
    try:
        if mode == "no_mask":
            assert faulty.estimate(frame, mask, None).accepted  # estimates are not its target
            assert faulty.segment(frame.rgb, "red lego brick") == []
            assert faulty.segment(frame.rgb, "red lego brick") != []  # count 1: once only
        else:
            assert faulty.segment(frame.rgb, "red lego brick") != []  # masks are not its target
            first, second = (faulty.estimate(frame, mask, None) for _ in range(2))
            assert not first.accepted and first.score == 0.0
            assert second.accepted
    finally:
        oracle.close()
    assert [k for k, _ in log] == ["perception_dropout"]


def test_a_perception_outlier_moves_the_estimate_far(cells: list[SimCell]) -> None:
    cell = _cell(cells)
    spec = parse_task(deep_merge(task("lego_stack")[0], {"faults": [
        {"type": "perception_outlier", "probability": 1.0, "count": 3,
         "trans_mm": [20.0, 60.0], "rot_deg": [10.0, 30.0]}]}))  # fmt: skip
    oracle = OracleAdapter(cell.sim.ground_truth, None, 0, OBJECTS)  # no noise of its own
    faulty = FaultyPerception(oracle, oracle, spec.faults, 1, lambda k, d: None)
    truth = cell.sim.ground_truth.object_pose("brick")
    mask = Mask.from_bool(np.ones((4, 4), dtype=bool), 1.0, "red lego brick")
    frame = cell.robot.capture("wrist")
    try:
        for _ in range(3):
            dp, dr = faulty.estimate(frame, mask, None).pose.distance(truth)
            assert 0.02 <= dp <= 0.06 and np.radians(10) - 1e-9 <= dr <= np.radians(30) + 1e-9
        assert faulty.estimate(frame, mask, None).pose.distance(truth)[0] < 1e-9  # count 3
    finally:
        oracle.close()


def _in_hand(cell: SimCell) -> Pose:
    sim = cell.sim
    hand = sim.data.body("hand")
    return Pose(hand.xpos.copy(), hand.xquat.copy()).inv() @ sim.ground_truth.object_pose("brick")


def test_a_slip_moves_the_held_part_in_the_fingers(cells: list[SimCell]) -> None:
    cell = _cell(cells, {"type": "slip", "delay": [0.0, 0.0], "offset_mm": [4.0, 4.0]})
    data, spec = task("lego_stack")
    robot, sim = cell.robot, cell.sim
    brick = sim.ground_truth.object_pose("brick")
    for name, seconds in (("pregrasp", 2.5), ("grasp", 1.5)):
        start, goal = robot.state().ee_pose, brick @ spec.waypoints[name].pose
        n = round(seconds * 15)
        for k in range(1, n + 8):  # a straight line, then a few periods to settle
            robot.command(CartesianCommand(target=start.interpolate(goal, min(1.0, k / n))))
            robot.step()
    assert envelope_of(robot).stop is None
    robot.gripper(0.0, 70.0)
    before = None
    for _ in range(30):
        before = _in_hand(cell)
        robot.step()
        if "slip" in _kinds(cell):
            break
    assert _kinds(cell) == ["slip"] and sim.state().gripper_grasping
    assert before is not None
    moved = np.linalg.norm(_in_hand(cell).p - before.p)
    assert 2e-3 < moved < 6e-3  # a 4 mm jump; the pads' grip keeps it near there


def test_a_target_push_moves_the_target(cells: list[SimCell]) -> None:
    cell = _cell(cells, {"type": "target_push", **NOW, "offset_mm": [3.0, 3.0]})
    truth = cell.sim.ground_truth
    start = truth.object_pose("base_brick")
    cell.robot.step()  # the phase begins ...
    cell.robot.step()  # ... and the push acts
    moved = truth.object_pose("base_brick").p - start.p
    assert np.linalg.norm(moved[:2]) == pytest.approx(3e-3) and moved[2] == pytest.approx(0.0)
    assert _kinds(cell) == ["target_push"]


@pytest.mark.parametrize(
    ("mode", "limit"),
    [
        ("nan", "command_not_finite"),
        ("huge_force", "command_force"),
        ("far_target", "command_workspace"),
    ],
)
def test_a_bad_action_is_refused_by_the_envelope(
    cells: list[SimCell], mode: str, limit: str
) -> None:
    cell = _cell(cells, {"type": "bad_action", "mode": mode, **NOW})
    robot = cell.robot
    robot.step()
    start = cell.sim.state().ee_pose.p.copy()
    robot.command(CartesianCommand.hold(robot.state()))  # the next command goes wrong
    stop = envelope_of(robot).stop
    assert stop is not None and stop.limit == limit
    for _ in range(15):
        robot.step()
    assert np.linalg.norm(cell.sim.state().ee_pose.p - start) < 1e-3
    assert _kinds(cell) == ["bad_action"]
