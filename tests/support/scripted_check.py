"""The scripted ground-truth insertion run phase by phase, checking the grasp holds on the way:
what each scene's tests assert first (the cell can do the task at all)."""

from __future__ import annotations

from sim.scenes import make_scene
from sim.scripted import ScriptedInsertion
from sim.sim_robot import SimRobot


def scripted_insertion_succeeds(scene: str, part: str, seeds: tuple[int, ...]) -> None:
    """Pick `part`, check it went up >= 60 mm with the retreat and sits at the scene's grasp
    height in the fingers (within 1.5 mm), then align, insert, release: success each seed."""
    robot = SimRobot(make_scene(scene), seed=seeds[0])
    for seed in seeds:
        robot.reset(seed)
        truth = robot.ground_truth
        rest = truth.object_pose(part).p.copy()
        script = ScriptedInsertion(robot, truth)
        for _ in script.pick():
            pass
        held = truth.object_pose(part).p
        # carried up with the 80 mm retreat (the TCP still lags its target by ~9 mm here)
        assert held[2] - rest[2] > 0.06, held - rest
        in_hand = robot.state().ee_pose.p[2] - held[2]
        assert abs(in_hand - truth.scene.config.grasp_height) < 1.5e-3, in_hand
        for phase in (script.to_segment_start, script.align, script.insert, script.release):
            for _ in phase():
                pass
        outcome = script.outcome()
        assert outcome.success, (seed, outcome)
    robot.close()
