"""Detect with the classical adapter (no ground truth in the loop) against the real cell."""

from __future__ import annotations

import numpy as np
import trimesh
from skills_cell import checker, robot, run, task

from sim.sim_robot import SimRobot
from skills.detect import Detect
from skills.motion import CartesianMove
from skills.perception.registry import make_perception
from skills.robot import Pose
from skills.skill import Result


def _detect(seed: int, name: str, prompt: str | None = None) -> tuple[Detect, Result, SimRobot]:
    _, spec = task("lego_stack")
    cell = robot("lego_stack", seed=seed)
    seg, est = make_perception(spec, cell, seed=0)
    detect = Detect(cell, CartesianMove(cell, checker(spec)), seg, est)
    obj = spec.objects[name]
    detect.start(prompt or obj.prompt, trimesh.load_mesh(obj.mesh), np.array(obj.search.centre))
    result, _ = run(detect, cell, 300)
    return detect, result, cell


def test_detect_finds_the_brick_within_a_millimetre() -> None:
    detect, result, cell = _detect(7, "brick")
    assert result.status == "success", result.reason
    assert detect.pose is not None and detect.estimate is not None
    truth = cell.ground_truth.object_pose("brick")
    # The brick looks the same turned half a turn: compare with the nearer twin.
    twins = [truth, truth @ Pose.from_xyz_rpy(np.zeros(3), (0.0, 0.0, np.pi))]
    dp, dr = min((t.distance(detect.pose) for t in twins), key=lambda e: e[0])
    assert dp < 1e-3 and dr < np.radians(3.3)
    assert detect.pose.rotation[2, 2] > 0.99  # canonical twin: z up
    assert detect.estimate.accepted and detect.estimate.score > 0.5


def test_detect_fails_when_nothing_matches_the_prompt() -> None:
    _, result, _ = _detect(0, "brick", prompt="purple lego brick")
    assert result.status == "failure"
    assert "coarse view: no 'purple lego brick' in the wrist image" in result.reason
