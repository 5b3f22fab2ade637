"""What a tree and a task refer to, checked at load time; a leaf that raises at run time.

Scene configs against the named scene's model, meshes (inside the task folder, really
meshes), names a leaf param takes from the task (objects, cameras), tree and task problems
reported in one pass, and a leaf whose damaged policy file raises: it fails with the reason
in the result and the trace, and the tree's fallback runs. The corpus in tests/bad_inputs/
covers the same kinds through the CLI (tests/crux/test_bad_inputs.py).
"""

from __future__ import annotations

import json
import shutil
import struct
from pathlib import Path

import pytest
from project import ROOT
from typer.testing import CliRunner

from crux.cli import app
from crux.compiler import compile_tree, validate_tree
from crux.meshes import mesh_problem
from crux.runner import Runner, RunStatus
from crux.trace import TraceWriter, read_table
from sim.scene_configs import SCENE_CONFIGS

POLICIES = ROOT / "tests" / "bad_inputs" / "policies"
PEG_TASK = ROOT / "tasks" / "peg_in_hole" / "task.yaml"


def test_every_scene_declares_the_config_model_validation_uses() -> None:
    from sim.scenes import SCENES

    assert set(SCENES) == set(SCENE_CONFIGS)
    for name, scene in SCENES.items():
        assert scene.config_type is SCENE_CONFIGS[name]


def test_mesh_check_accepts_meshes_and_refuses_what_is_not(tmp_path: Path) -> None:
    for shipped in sorted(ROOT.glob("tasks/*/meshes/*.stl")):
        assert mesh_problem(shipped) == "", shipped
    ascii_stl = tmp_path / "a.stl"
    facet = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n"
    ascii_stl.write_text(f"solid a\n{facet}endfacet\nendsolid a\n")
    obj = tmp_path / "a.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    ply = tmp_path / "a.ply"
    ply.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n0 0 0\n1 0 0\n0 1 0\n")
    for good in (ascii_stl, obj, ply):
        assert mesh_problem(good) == "", good
    short = tmp_path / "short.stl"  # a binary header that promises 2 triangles, holds 1
    short.write_bytes(b"\0" * 80 + struct.pack("<I", 2) + b"\0" * 50)
    secret = tmp_path / "secret.stl"
    secret.write_text("password=hunter2\n")
    assert "neither binary" in mesh_problem(short)
    assert "hunter2" not in mesh_problem(secret) and mesh_problem(secret)
    assert "not a mesh file" in mesh_problem(tmp_path / "a.yaml")


def _tree(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_names_from_the_task_are_checked_where_they_are_written(tmp_path: Path) -> None:
    """A misspelt object given to a subtree is reported at the includer's line, once, not
    at each leaf that uses it; a camera too; with a task mapping that lists no cameras the
    task spec's default cameras count."""
    _tree(
        tmp_path,
        "pick.yaml",
        "params:\n  object: {}\nroot:\n  sequence:\n"
        '    - detect: {object: "${params.object}"}\n'
        '    - grasp: {object: "${params.object}"}\n',
    )
    top = _tree(
        tmp_path,
        "top.yaml",
        "root:\n  sequence:\n"
        "    - subtree: {file: pick.yaml, params: {object: brik}}\n"
        "    - detect: {object: brick, camera: overveiw}\n",
    )
    task = {"objects": {"brick": {}, "base_brick": {}}}
    found = [str(p) for p in validate_tree(top, task=task, task_file="task.yaml")]
    assert found == [
        f"{top}:3:51: 'detect' param 'object' (given as ${{params.object}} at {tmp_path}/pick.yaml"
        ":5:24): no object 'brik' in task spec task.yaml [at sequence/pick/sequence/detect] "
        "(did you mean 'brick'?)",
        f"{top}:4:39: 'detect' param 'camera': no camera 'overveiw' in task spec task.yaml "
        "[at sequence/detect] (did you mean 'overview'?)",
    ]
    assert validate_tree(top, task=None) == []  # without a task there is nothing to check


def test_tree_and_task_problems_are_reported_in_one_pass(tmp_path: Path) -> None:
    """`crux run` with a bad task and a bad tree: both files' problems, exit 2, no run."""
    folder = tmp_path / "task"
    shutil.copytree(PEG_TASK.parent / "meshes", folder / "meshes")
    shutil.copytree(PEG_TASK.parent / "demo", folder / "demo")
    text = PEG_TASK.read_text().replace(
        "../../sim/assets/fr3.xml", str(ROOT / "sim/assets/fr3.xml")
    )
    (folder / "task.yaml").write_text(text.replace("config: {}", "config: {peg_mass: 1.0}"))
    tree = _tree(tmp_path, "t.yaml", "root:\n  sequence:\n    - detect: {object: hoel}\n")
    done = CliRunner().invoke(app, ["run", str(tree), "--task", str(folder / "task.yaml")])
    assert done.exit_code == 2, done.output
    assert "unknown key 'scene.config.peg_mass'" in done.output
    assert "no object 'hoel'" in done.output
    assert "SUCCESS" not in done.output and "FAILURE" not in done.output


@pytest.mark.parametrize(
    "damage",
    ["no_state_dim", "huge_header", "wrong_shape", "bad_json", "bad_config", "truncated"],
)
def test_damaged_policies_are_refused_before_loading(damage: str) -> None:
    """`load_policy` says what is wrong with the file, never KeyError or a safetensors error."""
    from skills.learning.checkpoint import load_policy
    from skills.learning.policy_files import PolicyFileError

    with pytest.raises(PolicyFileError, match=damage):
        load_policy(POLICIES / damage)


def _damaged_after_load(tmp_path: Path, text: str) -> Runner:
    """A tree naming an intact policy, compiled; then the sidecar loses `state_dim`, as a
    file damaged between validation and the run would."""
    for suffix in (".json", ".safetensors"):
        shutil.copy(POLICIES / f"intact{suffix}", tmp_path / f"p{suffix}")
    tree = compile_tree(_tree(tmp_path, "t.yaml", text.replace("POLICY", str(tmp_path / "p"))))
    sidecar = json.loads((tmp_path / "p.json").read_text())
    del sidecar["state_dim"]
    (tmp_path / "p.json").write_text(json.dumps(sidecar))
    return Runner(tree, max_ticks=20)


def test_a_leaf_that_raises_fails_with_its_reason_and_the_fallback_runs(tmp_path: Path) -> None:
    runner = _damaged_after_load(
        tmp_path,
        "root:\n  fallback:\n    name: seat\n    children:\n"
        "      - q_success: {name: q_check, held: peg, policy: POLICY}\n"
        "      - set: {name: plan_b, key: plan_b, value: true}\n",
    )
    trace = TraceWriter(tmp_path / "trace.sqlite", runner)
    runner.on_tick = trace.record
    result = runner.run()
    trace.close()
    assert result.outcome == RunStatus.SUCCESS
    stats = {s.path: s for s in result.stats}
    assert stats["seat/q_check"].failures == 1 and stats["seat/plan_b"].successes == 1
    changes = read_table(tmp_path / "trace.sqlite", "status_changes")
    failed = [c for c in changes if c["path"] == "seat/q_check" and c["new"] == "FAILURE"]
    assert len(failed) == 1
    assert failed[0]["feedback"].startswith("raised PolicyFileError: ")
    assert "no 'state_dim'" in failed[0]["feedback"]


def test_a_leaf_that_raises_ends_the_run_as_a_failure_naming_it(tmp_path: Path) -> None:
    runner = _damaged_after_load(
        tmp_path,
        "root:\n  sequence:\n    name: main\n    children:\n"
        "      - q_success: {name: q_check, held: peg, policy: POLICY}\n",
    )
    result = runner.run()
    assert result.outcome == RunStatus.FAILURE and result.exit_code == 1
    assert result.failure is not None and result.failure.path == "main/q_check"
    assert "raised PolicyFileError" in result.failure.reason
    assert "p.json: no 'state_dim'" in result.failure.reason
