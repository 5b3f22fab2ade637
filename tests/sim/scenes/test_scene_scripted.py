"""The key integration test: scripted ground-truth insertion on the real simulated cell."""

from __future__ import annotations

import numpy as np
import pytest

from sim.scenes import make_scene
from sim.scripted import ScriptedInsertion
from sim.sim_robot import SimRobot
from skills.robot import Pose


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


def test_brick_set_down_on_the_studs_without_pressing_is_partial() -> None:
    robot = SimRobot(make_scene("lego_stack"), seed=6)
    script = ScriptedInsertion(robot, robot.ground_truth)
    for phase in (script.pick, script.to_segment_start, script.align):
        for _ in phase():
            pass
    # Lower until the stud tops carry the brick (|F_z| > 1 N in position control), then let go.
    while abs(robot.state().wrench[2]) < 1.0:
        for _ in script.move_to(Pose(script.target.p - np.array([0, 0, 2e-4]), script.target.q)):
            pass
    for _ in script.release():
        pass
    # On the 1.7 mm studs, not pressed: the domes engage partly and the released brick rests
    # 1-1.7 mm proud (here rolled ~7 degrees about its long axis, one side further down).
    outcome = script.outcome()
    robot.close()
    assert outcome.partial and not outcome.success, outcome
    assert 0.5e-3 < outcome.depth_residual < 2e-3, outcome
