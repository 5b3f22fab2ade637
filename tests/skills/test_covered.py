"""The `covered` seat check on the real simulated cell: a brick a stud pitch over or turned a
quarter lies at the seated height (the seat probe passes it) but leaves the base's top in view
(issue 28, item 3)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import py_trees
import pytest
from skills_cell import robot, task

from behaviours.context import RunContext
from behaviours.manipulation import CONTACT_KEY
from behaviours.skill_leaf import pose_key
from crux.compiler import compile_tree
from crux.evaluation.fault_injection import FaultInjector
from crux.evaluation.fault_models import CameraDropout
from crux.runner import Runner, RunResult, RunStatus
from sim.scenes.lego_stack import HEIGHT, PITCH, STUD_H
from skills.robot import Pose

# as in trees/lego_stack.yaml
TREE = "root:\n  covered: {name: covers_base, target: base_brick, low: 0.0086, high: 0.0123}\n"


def _placed(
    tmp_path: Path, dx: float, dy: float, turn: float, touch: float, blank: bool = False
) -> RunResult:
    """The brick released on the base at (dx, dy) m and `turn` rad from its seat, the probe's
    touch `touch` m along the brick's length from its centre; the base's pose known. `blank`:
    every wrist frame arrives empty (the fault injector's camera dropout)."""
    cell = robot("lego_stack")
    scene = cell.scene
    assert scene is not None
    base = cell.ground_truth.object_pose("base_brick")
    brick = base.apply(np.array([dx, dy, HEIGHT]))
    scene.set_pick_pose(cell.model, cell.data, brick, base.yaw + turn)
    mujoco.mj_forward(cell.model, cell.data)
    top = Pose(brick, base.q).apply(np.array([touch * np.cos(turn), touch * np.sin(turn), 0.0]))
    contact = Pose(top + np.array([0.0, 0.0, HEIGHT + STUD_H + 0.0075]), (0.0, 1.0, 0.0, 0.0))
    tree = tmp_path / "t.yaml"
    tree.write_text(TREE)
    data, _ = task("lego_stack")
    dropout = CameraDropout(type="camera_dropout", probability=1.0, count=100)
    seen = FaultInjector(cell, [dropout], seed=0).below if blank else cell
    compiled = compile_tree(tree, task=data, task_file="task.yaml", context=RunContext(robot=seen))
    runner = Runner(compiled, max_ticks=200)
    py_trees.blackboard.Blackboard.set(pose_key("base_brick"), base)
    py_trees.blackboard.Blackboard.set(CONTACT_KEY, contact)
    result = runner.run()
    seated = cell.ground_truth.outcome().success
    assert seated == (dx == dy == turn == 0.0)  # the states are what the test says
    return result


@pytest.mark.parametrize("touch", [0.0, 0.012])  # the grasp 12 mm along the pads at 12 mm noise
def test_a_seated_brick_covers_the_base(tmp_path: Path, touch: float) -> None:
    result = _placed(tmp_path, 0.0, 0.0, 0.0, touch)
    assert result.outcome == RunStatus.SUCCESS, result.failure


@pytest.mark.parametrize(
    ("dx", "dy", "turn"),
    # seed 93 of the learned tree at 12 mm (46542ef): 11.5 mm off, yaw 0.2 deg, at the seated
    # height, the seat probe passed it (-0.22 mm): a pitch along and one across
    [
        (PITCH, 0.0, 0.0),
        (-PITCH, 0.0, 0.0),
        (0.0, PITCH, 0.0),
        (PITCH, PITCH, 0.0),
        (0.0, 0.0, np.pi / 2),
    ],
    ids=["pitch_along", "pitch_back", "pitch_across", "pitch_diagonal", "quarter_turn"],
)
def test_a_brick_off_its_seat_leaves_the_base_in_view(
    tmp_path: Path, dx: float, dy: float, turn: float
) -> None:
    result = _placed(tmp_path, dx, dy, turn, 0.012)
    assert result.outcome == RunStatus.FAILURE and result.failure is not None
    assert result.failure.path == "covers_base"
    area = float(result.failure.reason.split("uncovered: ")[1].split(" mm^2")[0])
    # 8 x 16 mm of the base's top uncovered at the least, the part of it next to the brick
    # hidden when the camera is over the brick's other end (the leaf allows 20 mm^2)
    assert area >= 80.0, result.failure.reason


@pytest.mark.parametrize("dx", [0.0, PITCH], ids=["seated", "pitch_along"])
def test_a_blank_view_is_no_proof_of_cover(tmp_path: Path, dx: float) -> None:
    # an empty frame has no depth, so no uncovered top either: it must not pass a brick
    result = _placed(tmp_path, dx, 0.0, 0.0, 0.012, blank=True)
    assert result.outcome == RunStatus.FAILURE and result.failure is not None
    assert result.failure.path == "covers_base"
    assert "the view shows depth on 0 of the 6362 mm^2" in result.failure.reason
