"""The key integration test: scripted ground-truth insertion on the real simulated cell."""

from __future__ import annotations

import pytest

from sim.scenes import make_scene
from sim.scripted import ScriptedInsertion
from sim.sim_robot import SimRobot


@pytest.mark.parametrize("scene_name", ["lego_stack", "peg_in_hole"])
def test_scripted_insertion_succeeds_in_at_least_19_of_20_seeds(scene_name: str) -> None:
    robot = SimRobot(make_scene(scene_name), seed=0)
    failures = []
    for seed in range(20):
        robot.reset(seed)
        outcome = ScriptedInsertion(robot, robot.ground_truth).run()
        if not outcome.success:
            failures.append((seed, outcome))
    robot.close()
    assert len(failures) <= 1, failures


def test_scripted_insertion_with_chamfer_and_wider_clearance() -> None:
    robot = SimRobot(make_scene("peg_in_hole", chamfer=0.001, clearance=3e-4), seed=3)
    outcome = ScriptedInsertion(robot, robot.ground_truth).run()
    robot.close()
    assert outcome.success and outcome.depth_residual < 1e-3
