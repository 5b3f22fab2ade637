"""Task spec validation (file:line:col like trees) and the demonstration record round trip."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import yaml
from skills_cell import ROOT, task

from crux.demo import record
from crux.problems import Problems
from crux.task import load_task, parse_task
from skills.robot import Pose

LEGO = ROOT / "tasks" / "lego_stack"


def _copy_task(tmp: Path) -> Path:
    """The Lego task in a temporary folder, robot description pointing back to the repo."""
    text = (LEGO / "task.yaml").read_text()
    text = text.replace("../../sim/assets/fr3.xml", str(ROOT / "sim" / "assets" / "fr3.xml"))
    (tmp / "task.yaml").write_text(text)
    shutil.copytree(LEGO / "meshes", tmp / "meshes")
    return tmp / "task.yaml"


def _line_of(path: Path, needle: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if needle in line)


def test_the_shipped_task_specs_load_with_their_waypoints() -> None:
    for name in ("lego_stack", "peg_in_hole"):
        _, spec = task(name)
        assert set(spec.waypoints) == {"pregrasp", "grasp", "preinsert", "insert"}
        assert Path(spec.objects[spec.demonstration.pick_object].mesh).is_file()


def test_problems_are_reported_at_file_line_col(tmp_path: Path) -> None:
    path = _copy_task(tmp_path)
    text = path.read_text()
    text = text.replace("force_threshold: 3.0", "force_threshold: strong")
    text = text.replace("  max_steps: 150", "  max_step: 150")
    text = text.replace("mesh: meshes/base_brick.stl", "mesh: meshes/missing.stl")
    text = text.replace("adapter: classical", "adapter: magic")
    path.write_text(text)
    problems = Problems()
    data, _ = load_task(str(path), problems)
    assert data is None
    found = {(p.line, p.message.split(":")[0]) for p in problems}
    shown = "\n".join(str(p) for p in problems)
    assert (_line_of(path, "force_threshold"), "'critical_segment.force_threshold'") in found, shown
    assert (_line_of(path, "max_step:"), "unknown key 'critical_segment.max_step'") in found, shown
    assert (_line_of(path, "adapter: magic"), "'perception.adapter'") in found, shown
    assert any("did you mean 'max_steps'" in p.hint for p in problems), shown
    assert all(p.file == str(path) for p in problems)
    # The missing mesh is found once the rest is valid.
    path.write_text(
        text.replace("strong", "3.0")
        .replace("max_step:", "max_steps:")
        .replace("magic", "classical")
    )
    problems = Problems()
    shutil.copytree(LEGO / "demo", tmp_path / "demo")
    assert load_task(str(path), problems)[0] is None
    assert [p.line for p in problems] == [_line_of(path, "missing.stl")]
    assert "no mesh file" in problems[0].message


def test_waypoint_file_problems_point_into_the_waypoint_file(tmp_path: Path) -> None:
    path = _copy_task(tmp_path)
    (tmp_path / "demo").mkdir()
    wp = tmp_path / "demo" / "waypoints.yaml"
    wp.write_text("grasp:\n  frame: brick\n  p: [0.0, 0.0]\n")
    problems = Problems()
    assert load_task(str(path), problems)[0] is None
    assert [(p.file.endswith("demo/waypoints.yaml"), p.line) for p in problems] == [(True, 3)]


def test_demo_record_round_trip(tmp_path: Path) -> None:
    path = _copy_task(tmp_path)
    shutil.rmtree(tmp_path / "meshes")  # record exports them
    data, _ = load_task(str(path), Problems(), check_files=False)
    assert data is not None
    summary = record(tmp_path, parse_task(data))
    assert summary["outcome"]["success"]
    # The recorded task now loads completely: meshes exported, waypoints found.
    problems = Problems()
    data, _ = load_task(str(path), problems)
    assert data is not None, problems
    spec = parse_task(data)
    wp = spec.waypoints
    # Pick waypoints: the TCP at the scene's grasp height (11 mm) above the brick's bottom,
    # pointing down; the pre-grasp 8 cm (the scripted approach height) above it.
    assert abs(wp["grasp"].p[2] - 0.011) < 1.5e-3
    assert np.allclose(np.array(wp["pregrasp"].p) - wp["grasp"].p, [0, 0, 0.08], atol=1e-5)
    assert abs(wp["grasp"].pose.rotation[2, 2] + 1.0) < 1e-3
    # Seated: one brick height (9.6 mm) above the base brick's frame, within the seat tolerance.
    assert abs(wp["insert"].p[2] - 0.0096) < 0.3e-3
    assert np.linalg.norm(wp["insert"].p[:2]) < 0.1e-3
    demo = tmp_path / "demo"
    with np.load(demo / "trajectory.npz") as npz:
        n = len(npz["time"])
        assert npz["ee_pose"].shape == (n, 7) and npz["wrench"].shape == (n, 6)
        assert npz["object_pose"].shape == (n, 2, 7)
        assert np.all(np.diff(npz["time"]) > 0)
        last = npz["object_pose"][-1]
    # The stored poses and the derived waypoint agree: the last frame is the seated brick.
    seated = Pose(last[1, :3], last[1, 3:]).inv() @ Pose(last[0, :3], last[0, 3:])
    assert np.allclose(seated.p, wp["insert"].p, atol=2e-6)
    events = json.loads((demo / "events.json").read_text())
    widths = [e["width"] for e in events["gripper_events"]]
    assert 0.0 in widths and widths[-1] > 0.05  # closed on the brick, opened at the end
    assert (tmp_path / "meshes" / "brick.stl").stat().st_size > 0
    assert "do not edit" in (demo / "waypoints.yaml").read_text()
    yaml.safe_load((demo / "waypoints.yaml").read_text())
