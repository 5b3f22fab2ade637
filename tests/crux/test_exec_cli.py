"""The `crux` CLI through real subprocesses: exit codes, SIGINT halting, rendering, schema."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from xml.etree import ElementTree

import jsonschema
import yaml
from project import ROOT

CRUX = str(Path(sys.executable).parent / "crux")
DEMO = ROOT / "trees" / "demo.yaml"


def crux(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [CRUX, *args], cwd=cwd, capture_output=True, text=True, timeout=60, check=False
    )


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text))
    return path


def test_run_demo_succeeds_with_progress_and_statistics(tmp_path: Path) -> None:
    done = crux("run", str(DEMO), "--fast", cwd=tmp_path)  # its runs/ folder goes there
    assert done.returncode == 0, done.stderr
    assert "SUCCESS after" in done.stdout
    assert "pick_insert/insert/seat_and_confirm/seat/push_down" in done.stdout  # progress + table
    assert "per-node statistics" in done.stdout
    assert "brick_2x4 inserted" in done.stderr  # the log leaf


def test_run_failure_exits_1_and_names_the_cause(tmp_path: Path) -> None:
    tree = write(
        tmp_path / "t.yaml",
        """
        root:
          sequence:
            name: main
            children:
              - running: {ticks: 2}
              - fail: {name: grasp, reason: nothing between the fingers}
        """,
    )
    done = crux("run", str(tree), "--fast", cwd=tmp_path)
    assert done.returncode == 1
    assert "FAILURE after 3 ticks" in done.stdout
    assert "main/grasp: nothing between the fingers" in done.stdout


def test_run_refuses_an_invalid_tree_with_exit_2_before_ticking(tmp_path: Path) -> None:
    tree = write(
        tmp_path / "t.yaml", "root:\n  sequence:\n    - log: {message: moving}\n    - wiat\n"
    )
    done = crux("run", str(tree), "--fast", cwd=tmp_path)
    assert done.returncode == 2
    assert f"{tree}:4:7: unknown node type 'wiat'" in done.stderr
    assert "moving" not in done.stderr and "tick" not in done.stdout


def test_run_max_ticks_exits_1(tmp_path: Path) -> None:
    tree = write(tmp_path / "t.yaml", "root: {running: {name: slow, ticks: 50}}\n")
    done = crux("run", str(tree), "--fast", "--max-ticks", "4", cwd=tmp_path)
    assert done.returncode == 1
    assert "MAX_TICKS after 4 ticks" in done.stdout
    assert "halted: slow" in done.stdout


def test_validate_reports_every_file_and_exits_2(tmp_path: Path) -> None:
    good = write(tmp_path / "good.yaml", "root: succeed\n")
    line = "  retry: {attempts: many, child: succeed}"
    bad = write(tmp_path / "bad.yaml", f"root:\n{line}\n")
    done = crux("validate", str(good), str(bad))
    assert done.returncode == 2
    assert f"{good}: ok" in done.stdout
    assert f"{bad}:2:{line.index('many') + 1}: param 'attempts'" in done.stderr
    assert "1 problem(s)" in done.stderr
    assert crux("validate", str(good), str(DEMO)).returncode == 0


def test_params_from_the_command_line(tmp_path: Path) -> None:
    write(
        tmp_path / "t.yaml",
        """
        params: {label: {}, force: {default: 5.0}}
        root:
          sequence:
            - set: {key: force, value: "${params.force}"}
            - check: {key: force, greater_than: 12.0}
            - log: {message: "${params.label} at ${params.force} N"}
        """,
    )
    done = crux("run", "t.yaml", "-p", "label=insert", "-p", "force=12.5", "--fast", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "insert at 12.5 N" in done.stderr  # VALUE is YAML: 12.5 is a number
    assert crux("run", "t.yaml", "-p", "label=x", "--fast", cwd=tmp_path).returncode == 1
    missing = crux("validate", "t.yaml", cwd=tmp_path)
    assert missing.returncode == 2
    assert "param 'label' has no default and no value was given" in missing.stderr


def test_task_names_resolve_under_tasks_and_problems_point_into_the_spec(tmp_path: Path) -> None:
    # only the lookup and located errors: what a valid spec holds is the task schema's business
    write(tmp_path / "tasks" / "peg" / "task.yaml", "objects: [brick\n")
    write(tmp_path / "t.yaml", "root: succeed\n")
    broken = crux("validate", "t.yaml", "--task", "peg", cwd=tmp_path)
    assert broken.returncode == 2
    assert broken.stderr.startswith("tasks/peg/task.yaml:2:1: YAML syntax error")
    missing = crux("run", "t.yaml", "--task", "pge", "--fast", cwd=tmp_path)
    assert missing.returncode == 2
    assert "no task spec 'pge'" in missing.stderr and "did you mean 'peg'?" in missing.stderr


def test_sigint_halts_every_running_leaf_and_exits_130(tmp_path: Path) -> None:
    tree = write(
        tmp_path / "t.yaml",
        """
        root:
          parallel:
            name: cell
            children:
              - running: {name: arm, ticks: 100000}
              - running: {name: gripper, ticks: 100000}
        """,
    )
    proc = subprocess.Popen(
        [CRUX, "run", str(tree), "--rate", "50"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline()  # the first progress line: the tree is ticking
        assert "cell/" in first
        time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "INTERRUPTED after" in out
    assert "halted: cell/arm" in out and "halted: cell/gripper" in out
    # each leaf's own halt path ran exactly once
    assert err.count("cell/arm: halted after") == 1
    assert err.count("cell/gripper: halted after") == 1


def test_show_renders_ascii_dot_svg_and_png(tmp_path: Path) -> None:
    ascii_tree = crux("show", str(DEMO))
    assert ascii_tree.returncode == 0
    assert ascii_tree.stdout.startswith("pick_insert  sequence\n")
    assert "├── detect  retry  attempts=3\n" in ascii_tree.stdout  # name, type, params
    assert "push_down  running  ticks=4" in ascii_tree.stdout
    dot = crux("show", str(DEMO), "--format", "dot")
    assert dot.stdout.lstrip().startswith("digraph") and "move_to_preinsert" in dot.stdout
    svg_file, png_file = tmp_path / "t.svg", tmp_path / "t.png"
    assert crux("show", str(DEMO), "-f", "svg", "-o", str(svg_file)).returncode == 0
    svg = ElementTree.parse(svg_file).getroot()
    assert svg.tag.endswith("svg")
    assert "push_down" in svg_file.read_text()
    assert crux("show", str(DEMO), "-f", "png", "-o", str(png_file)).returncode == 0
    assert png_file.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = write(tmp_path / "bad.yaml", "root: {sequence: []}\n")
    assert crux("show", str(bad)).returncode == 2


def test_schema_accepts_the_shipped_trees_and_rejects_unknown_nodes(tmp_path: Path) -> None:
    done = crux("schema")
    assert done.returncode == 0
    schema = json.loads(done.stdout)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    for path in [DEMO, *sorted((ROOT / "trees").rglob("*.yaml"))]:
        errors = list(validator.iter_errors(yaml.safe_load(path.read_text())))
        assert errors == [], f"{path}: {errors[0].message}"
    node_types = schema["$defs"]["node"]["anyOf"][0]["allOf"][0]["properties"]
    assert {"wait", "guard", "subtree"} <= set(node_types)
    for wrong in (
        {"root": {"wiat": {"seconds": 1}}},
        {"root": {"wait": {"seconds": 1, "secnds": 2}}},
        {"root": {"retry": {"attempts": 2}}},
        {"root": {"wait": {"seconds": "soon"}}},
    ):
        assert list(validator.iter_errors(wrong)), wrong
    assert not list(validator.iter_errors({"root": {"wait": {"seconds": "${task.settle}"}}}))
