"""Detect, pick, planned insert and push-down as skills on the Lego scene, perceiving with the
oracle adapter at zero noise (ground truth enters only through that adapter)."""

from __future__ import annotations

import numpy as np
import trimesh
from skills_cell import checker, robot, run, task

from sim.scripted import ScriptedInsertion
from skills.detect import Detect
from skills.grasp import Grasp
from skills.insert import PlannedInsert, press_command
from skills.motion import CartesianMove
from skills.perception.registry import make_perception
from skills.push_down import PushDown
from skills.robot import Pose


def test_planned_insert_and_push_down_seat_the_brick() -> None:
    data, spec = task("lego_stack")
    data["perception"] = {**data["perception"], "adapter": "oracle"}
    spec = type(spec).model_validate(data)
    cell = robot("lego_stack", seed=4)
    seg, est = make_perception(spec, cell, seed=0)
    move = CartesianMove(cell, checker(spec))
    poses: dict[str, Pose] = {}
    for name in ("base_brick", "brick"):
        obj = spec.objects[name]
        detect = Detect(cell, move, seg, est)
        detect.start(obj.prompt, trimesh.load_mesh(obj.mesh), np.array(obj.search.centre))
        result, _ = run(detect, cell, 300)
        assert result.status == "success", result.reason
        assert detect.pose is not None
        poses[name] = detect.pose
    wp = spec.waypoints
    for name, speed in (("pregrasp", 0.1), ("grasp", 0.03)):
        move.start(poses["brick"] @ wp[name].pose, speed=speed)
        assert run(move, cell, 200)[0].status == "success"
    grasp = Grasp(cell)
    grasp.start(force=70.0)
    assert run(grasp, cell, 40)[0].status == "success"
    offset = cell.state().ee_pose.inv() @ poses["brick"]
    target = poses["base_brick"]
    move.start(target @ wp["preinsert"].pose @ offset.inv())
    assert run(move, cell, 200)[0].status == "success"
    cs = spec.critical_segment
    insert = PlannedInsert(cell)
    goal = target @ wp["insert"].pose @ offset.inv()
    insert.start(goal, cs, 4.0)
    result, _ = run(insert, cell, 120)
    assert result.status == "success", result.reason
    assert insert.pressing  # it finished in force mode
    outcome = cell.ground_truth.outcome()
    assert outcome.success or outcome.partial
    assert outcome.xy_error < 0.5e-3
    push = PushDown(cell)
    push.start(spec.push_down.force, spec.push_down.duration)
    result, _ = run(push, cell, 60)
    assert result.status == "success", result.reason
    assert push.peak >= 0.8 * spec.push_down.force
    assert cell.ground_truth.outcome().success
    # the force builds on the seated brick, but a hold longer than the timeout cannot finish
    push.start(spec.push_down.force, duration=2.0, timeout=1.0)
    result, _ = run(push, cell, 40)
    assert result.status == "failure"
    assert "never held" in result.reason and "nothing underneath" not in result.reason


def test_push_down_fails_with_nothing_underneath() -> None:
    cell = robot("lego_stack")
    push = PushDown(cell)
    push.start(force=10.0, duration=0.5, timeout=1.0)
    result, ticks = run(push, cell, 40)
    assert result.status == "failure"
    assert "nothing underneath" in result.reason
    assert ticks == 16  # the 1 s timeout at 15 Hz, plus the tick that reports it


def test_a_brick_resting_on_the_studs_is_not_taken_for_seated() -> None:
    """The estimate says the goal is 3 mm aside and 2 mm higher than it is: the brick lands on
    the stud tops, where the TCP is within epsilon of the (wrong) goal height. Judged by the
    goal height alone that is "seated"; judged by travel since contact it is not."""
    _, spec = task("lego_stack")
    cs = spec.critical_segment
    outcomes = {}
    for seat_travel in (None, cs.seat_travel):
        cell = robot("lego_stack", seed=1)
        script = ScriptedInsertion(cell, cell.ground_truth)  # set-up with ground truth
        for _ in script.pick():
            pass
        for _ in script.to_segment_start():
            pass
        true_goal = script.insert_tcp()
        wrong = Pose(true_goal.p + np.array([0.003, 0.0, 0.002]), true_goal.q)
        insert = PlannedInsert(cell)
        segment = cs.model_copy(update={"success_epsilon": 0.0005, "seat_travel": seat_travel})
        insert.start(wrong, segment, 3.0)
        result, _ = run(insert, cell, 60)
        outcomes[seat_travel] = (result.status.value, cell.ground_truth.outcome().success)
    assert outcomes[None] == ("success", False)  # fooled by the estimated height
    assert outcomes[cs.seat_travel] == ("failure", False)


def test_press_command_softens_only_the_axes_it_is_given() -> None:
    # the yaw search's sink lets the hole's walls turn the peg (yaw) and straighten it (tilt)
    target = Pose.from_xyz_rpy(np.zeros(3), (0.0, 0.0, 0.0))
    default = press_command(target, 2.0).stiffness
    soft = press_command(target, 2.0, tilt_stiffness=3.0, yaw_stiffness=3.0).stiffness
    assert np.allclose(soft[3:], 3.0) and np.allclose(soft[:3], default[:3])
    only_yaw = press_command(target, 2.0, yaw_stiffness=3.0).stiffness
    assert only_yaw[5] == 3.0 and np.allclose(only_yaw[:5], default[:5])
    assert default[5] > 3.0  # the controller's own is stiffer
