"""The MP & PE trees end to end in the simulated cell, the retry path, and the contact guard."""

from __future__ import annotations

import shutil
import subprocess
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
from skills_cell import ROOT, robot, task

from behaviours.context import RunContext
from crux.compiler import compile_tree
from crux.runner import Runner, RunStatus
from sim.scenes.base import PlacementCheck
from sim.sim_robot import SimRobot

CRUX = str(ROOT / ".venv" / "bin" / "crux")
LEGO_TREE = ROOT / "trees" / "lego_stack_mppe.yaml"


def _runner(tree: Path, data: dict[str, Any], cell: SimRobot, **kw: Any) -> Runner:
    context = RunContext(robot=cell)
    compiled = compile_tree(tree, task=data, task_file="task.yaml", context=context)
    return Runner(compiled, max_ticks=1500, **kw)


def _inline_tree(tmp_path: Path, name: str, text: str) -> Path:
    """Write a test's tree, given as an indented YAML string, to `tmp_path/name.yaml`, beside
    a copy of the shipped subtrees (includes stay inside the tree's folder)."""
    if not (tmp_path / "subtrees").exists():
        shutil.copytree(ROOT / "trees" / "subtrees", tmp_path / "subtrees")
    tree = tmp_path / f"{name}.yaml"
    tree.write_text(textwrap.dedent(text))
    return tree


def _pick_then(target: str, part: str, steps: str) -> str:
    """A test tree's text: detect `target`, pick `part` (the MP & PE pick subtree), then
    `steps` (YAML list items, indented as a block of their own)."""
    pick = "subtrees/mppe_pick.yaml"  # the copy beside the test's tree (_inline_tree)
    head = f"""\
root:
  sequence:
    name: s
    children:
      - detect: {{name: find_target, object: {target}}}
      - subtree:
          name: try
          file: {pick}
          params:
            object: {part}
            pregrasp: ${{task.waypoints.pregrasp}}
            grasp: ${{task.waypoints.grasp}}
"""
    return head + textwrap.indent(textwrap.dedent(steps).strip("\n") + "\n", " " * 6)


def test_crux_run_stacks_the_brick_with_classical_perception(tmp_path: Path) -> None:
    runs = ["--runs", str(tmp_path / "runs")]  # not the checkout's runs/
    done = subprocess.run(
        [CRUX, "run", str(LEGO_TREE), "--task", "lego_stack", "--fast", "--seed", "3", *runs],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        env={"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin"},
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "SUCCESS after" in done.stdout
    assert "mppe/place/insert/seat/guarded/planned_insert" in done.stdout


def test_a_failed_grasp_is_retried_with_a_fresh_detection() -> None:
    data, _ = task("lego_stack")
    data["perception"] = {**data["perception"], "adapter": "oracle"}
    cell = robot("lego_stack", seed=5)
    scene, moved = cell.scene, []

    def nudge(runner: Runner) -> None:
        # After the first detection, the brick is taken away (5 cm along x): the first grasp
        # closes on nothing; the retry must look again and pick it where it now lies.
        if not moved and runner.tip() == "mppe/pick/try/pick/pregrasp":
            old = cell.ground_truth.object_pose("brick")
            assert scene is not None
            scene.set_pick_pose(cell.model, cell.data, old.p + [0.05, 0.0, 0.0], old.yaw)
            moved.append(old)

    result = _runner(LEGO_TREE, data, cell, on_tick=nudge).run()
    assert moved
    assert result.outcome == RunStatus.SUCCESS, result.failure
    close = next(s for s in result.stats if s.path == "mppe/pick/try/pick/close")
    find = next(s for s in result.stats if s.path == "mppe/pick/try/pick/find")
    failed = [(s.path, s.failures) for s in result.stats if s.failures]
    assert close.failures == 1 and close.successes == 1, failed
    assert find.successes == 2
    assert cell.ground_truth.outcome().success


def test_contact_guard_halts_its_child_and_the_robot_holds(tmp_path: Path) -> None:
    tree = _inline_tree(
        tmp_path,
        "guarded",
        """
            root:
              guard:
                name: guarded
                condition: {contact_guard: {max_force: 4.0}}
                child:
                  approach_until_contact:
                    {name: press, speed: 0.05, force_threshold: 30.0, max_travel: 0.6}
            """,
    )
    data, _ = task("lego_stack")
    cell = robot("lego_stack")
    result = _runner(tree, data, cell).run()
    assert result.outcome == RunStatus.FAILURE
    assert result.failure is not None
    assert result.failure.path == "guarded/contact_guard"
    assert "contact force" in result.failure.reason
    # The guarded approach was halted: the pose is held, the force does not build to 30 N.
    for _ in range(15):
        cell.step()
    assert np.linalg.norm(cell.state().wrench[:3]) < 10.0


def test_both_mppe_trees_validate_against_their_tasks_and_not_across() -> None:
    def validate(tree: str, task_name: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [CRUX, "validate", f"trees/{tree}", "--task", task_name],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )

    assert validate("lego_stack_mppe.yaml", "lego_stack").returncode == 0
    assert validate("peg_insert_mppe.yaml", "peg_in_hole").returncode == 0
    # The peg tree names objects the Lego task lacks: rejected at load time, where it names them.
    crossed = validate("peg_insert_mppe.yaml", "lego_stack")
    assert crossed.returncode == 2
    assert "trees/peg_insert_mppe.yaml:9:45: 'detect' param 'object': no object 'hole'" in (
        crossed.stderr
    )


def test_seated_compares_the_tcp_with_the_recorded_contact(tmp_path: Path) -> None:
    import py_trees

    from behaviours.manipulation import CONTACT_KEY
    from skills.robot import Pose

    tree = _inline_tree(
        tmp_path,
        "seat",
        """
            root:
              sequence:
                name: s
                children:
                  - approach_until_contact: {name: touch, speed: 0.05, max_travel: 0.6}
                  - seated: {name: check, travel: 0.001}
            """,
    )
    data, _ = task("lego_stack")
    cell = robot("lego_stack")
    result = _runner(tree, data, cell).run()
    # pressing on the table goes nowhere below the contact: not seated, and it says so
    assert result.outcome == RunStatus.FAILURE and result.failure is not None
    assert result.failure.path == "s/check" and "not seated" in result.failure.reason
    contact: Pose = py_trees.blackboard.Blackboard.get(CONTACT_KEY)
    assert abs(contact.p[2] - cell.state().ee_pose.p[2]) < 0.001  # recorded where it touched
    # a contact recorded 1.7 mm above the TCP (a brick that went down its studs) is seated
    lifted = Pose(cell.state().ee_pose.p + [0.0, 0.0, 0.0017], contact.q)
    check = tmp_path / "check.yaml"
    check.write_text("root:\n  seated: {name: check, travel: 0.001}\n")
    runner = _runner(check, data, cell)  # a new run starts from an empty blackboard
    py_trees.blackboard.Blackboard.set(CONTACT_KEY, lifted)
    assert runner.run().outcome == RunStatus.SUCCESS


def test_spiral_centred_here_starts_where_the_part_is_not_at_the_goal(tmp_path: Path) -> None:
    # The part is brought 4 mm (x) off the planned goal and turned 0.1 rad, as a learned insert
    # may leave it. `centre: here` spirals from there; `goal` would first jump back (a jammed
    # peg turned > 3 rad/s that way and the safety envelope stopped the tree).
    steps = """
                  - transport:
                      name: aside
                      target: base_brick
                      held: brick
                      waypoint:
                        frame: base_brick
                        p: [0.004, 0.0, 0.016]
                        q: [0.99875, 0.0, 0.0, 0.04998]
                  - spiral_search:
                      name: spiral
                      target: base_brick
                      held: brick
                      waypoint: ${task.waypoints.insert}
                      force: 5.0
                      max_radius: 0.002
                      centre: here
            """
    tree = _inline_tree(tmp_path, "spiral", _pick_then("base_brick", "brick", steps))
    data, _ = task("lego_stack")
    data["perception"] = {**data["perception"], "adapter": "oracle"}
    cell = robot("lego_stack", seed=1)
    start: list[Any] = []
    poses: list[Any] = []

    def watch(runner: Runner) -> None:
        if runner.tip() == "s/spiral":
            poses.append(cell.state().ee_pose)
        elif not poses:
            start[:] = [cell.state().ee_pose]

    result = _runner(tree, data, cell, on_tick=watch).run()
    assert len(poses) > 10, result.failure
    drift = max(float(np.linalg.norm(p.p[:2] - start[0].p[:2])) for p in poses)
    turn = max(abs(p.yaw - start[0].yaw) for p in poses)
    # measured: here 0.7 mm / 0.000 rad; goal 3.3 mm (the brick on the studs stops the jump) / 0.100
    assert drift < 0.0025, f"the spiral left its start by {drift * 1e3:.1f} mm"
    assert turn < 0.03, f"the spiral turned the part by {turn:.3f} rad"


def _spiral_into_square_hole(tmp_path: Path, search: str) -> tuple[Any, PlacementCheck, float]:
    """Peg picked, carried over the hole and touched down with the hole's yaw estimated 1.2 deg
    off (an oracle bias), then spiral_search with `search` (extra YAML lines); returns (result,
    the ground truth's outcome, the TCP's yaw turn during the search in deg)."""
    steps = """
              - transport:
                  name: over
                  target: hole
                  held: peg
                  waypoint: ${task.waypoints.preinsert}
              - approach_until_contact: {name: touch, force_threshold: 3.0}
              - spiral_search:
                  name: spiral
                  target: hole
                  held: peg
                  waypoint: ${task.waypoints.insert}
                  force: 2.0
                  pitch: 0.00015
                  max_radius: 0.0016  # the MP & PE carry leaves the peg 1.2 mm off in y
                  speed: 0.004
                  centre: here
                  xy_stiffness: 5000.0
    """
    text = _pick_then("hole", "peg", f"{textwrap.dedent(steps).rstrip()}\n    {search}")
    tree = _inline_tree(tmp_path, "spiral_yaw", text)
    data, _ = task("peg_in_hole")
    noise = {"distribution": "uniform", "axes": "planar", "bias_deg": 1.2}  # planar: yaw only
    data["perception"] = {"adapter": "oracle", "noise": noise}
    cell = robot("peg_in_hole", seed=0)
    yaws: list[float] = []

    def watch(runner: Runner) -> None:
        if runner.tip() == "s/spiral":
            yaws.append(cell.state().ee_pose.yaw)

    result = _runner(tree, data, cell, on_tick=watch).run()
    turn = float(np.degrees(max(yaws) - min(yaws))) if yaws else 0.0
    return result, cell.ground_truth.outcome(), turn


def test_spiral_turns_through_yaw_offsets_into_a_square_hole(tmp_path: Path) -> None:
    # 0.1 mm clearance per side on a 20 mm square: the peg enters within ~0.6 deg of the
    # hole's yaw. Estimated 1.2 deg off, one spiral at the estimate never finds the opening;
    # turning by -1 deg (the second offset) brings it within 0.2 deg.
    one, on_top, _ = _spiral_into_square_hole(tmp_path, "")
    assert one.outcome == RunStatus.FAILURE and "no opening" in one.failure.reason, one.failure
    assert on_top.depth_residual > 0.02  # the hole is 25 mm deep
    turned, home, turn = _spiral_into_square_hole(tmp_path, "yaw_offsets: [0, -1, 1]")
    assert turned.outcome == RunStatus.SUCCESS, turned.failure
    assert home.success, home
    assert 0.8 < turn < 1.5, f"turned {turn:.2f} deg"  # to the -1 deg offset only
