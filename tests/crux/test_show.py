"""`crux show`: the task a tree is named after (as `crux collect` takes it), and drawings
that say what each node is without glyphs a font may lack."""

from __future__ import annotations

import re
from pathlib import Path
from xml.etree import ElementTree

import pytest
from project import ROOT
from typer.testing import CliRunner, Result

from crux.cli import app


@pytest.fixture(autouse=True)
def _at_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)  # tasks/NAME resolves under the current directory


def crux(*args: str) -> Result:
    return CliRunner().invoke(app, list(args))


def test_show_takes_the_task_the_tree_is_named_after() -> None:
    for tree in ("trees/lego_stack.yaml", "trees/lego_stack_mppe.yaml"):
        done = crux("show", tree)
        assert done.exit_code == 0, done.stderr
        assert done.stderr.startswith("task: lego_stack (named after"), done.stderr
        assert "find_target  detect  object='base_brick'" in done.stdout


def test_no_task_to_infer_is_one_line_saying_pass_task() -> None:
    done = crux("show", "trees/peg_insert.yaml", "-f", "png", "-o", "unused.png")
    assert done.exit_code == 2
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr
    assert "pass --task TASK" in lines[0] and "tasks/peg_insert/task.yaml" in lines[0]
    assert "trees/peg_insert.yaml:26:27" in lines[0]  # where the first ${task...} read is
    assert not (ROOT / "unused.png").exists()
    # crux collect infers the same way (crux.task.task_of_tree), and says the same
    done = crux("collect", "trees/peg_insert_collect.yaml", "--episodes", "1", "--out", "x")
    assert done.exit_code == 2
    assert done.stderr.strip().endswith("(no task is named after peg_insert_collect.yaml: "
                                        "tasks/peg_insert/task.yaml)")  # fmt: skip
    # a tree that reads no task spec needs none
    assert crux("show", "trees/demo.yaml").exit_code == 0


def test_drawing_labels_each_node_and_explains_its_marks(tmp_path: Path) -> None:
    dot = crux("show", "trees/demo.yaml", "-f", "dot").stdout
    # py_trees' drawing: the memory glyph (a box in most fonts), '*' on repeated names
    assert "\u24dc" not in dot and "*" not in dot
    # a leaf: its name, type and the params the tree sets
    assert "<b>set_1</b><br/><i>set</i><br/>" in dot and "key='gripper_closed'" in dot
    assert "value=False" in dot
    # memory: a double border on the (memory) sequence, explained in the legend
    memory = re.search(r"(\S+) \[label=<<b>pick_insert</b>[^\n]*peripheries=2", dot)
    assert memory is not None
    assert "double border</td>" in dot and "resumes at the RUNNING child" in dot
    svg_file = tmp_path / "demo.svg"
    assert crux("show", "trees/demo.yaml", "-f", "svg", "-o", str(svg_file)).exit_code == 0
    texts = [t.text or "" for t in ElementTree.parse(svg_file).iter() if t.tag.endswith("text")]
    assert "move_to_pregrasp" in texts and "running" in texts and "ticks=8" in texts
    assert "legend" in texts


def test_reactive_nodes_have_a_single_border(tmp_path: Path) -> None:
    tree = tmp_path / "t.yaml"
    tree.write_text(
        "root:\n  reactive_sequence:\n    name: watch\n    children:\n"
        "      - check: {key: a, equals: 1}\n      - sequence: [{wait: {seconds: 1}}]\n"
    )
    dot = crux("show", str(tree), "-f", "dot").stdout
    assert not re.search(r"<b>watch</b>[^\n]*peripheries", dot)
    assert re.search(r"<b><i>sequence</i></b>[^\n]*peripheries=2", dot)  # named by its type
