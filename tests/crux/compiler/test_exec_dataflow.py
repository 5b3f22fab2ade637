"""Explicit dataflow (issue 29, item 3): the leaves' ports, a tree's remapping, and the
check that every input is written before it is read on every path.

Expected positions are computed from the YAML text (`at`), never copied from the output.
"""

from __future__ import annotations

import inspect
import re
import textwrap
from pathlib import Path

import py_trees
import pytest
from project import ROOT

from behaviours.leaf import Leaf
from behaviours.manipulation import Approach
from behaviours.registry import LeafSpec, load_registry
from crux.compiler import compile_tree, validate_tree
from crux.problems import Problem
from crux.runner import Runner, RunStatus

REGISTRY = load_registry(plugins=False)
# What a leaf's code calls when it touches the blackboard (directly or through a helper).
ACCESS = re.compile(r"self\.(read|write|object_pose|held_goal)\b")
BASES = ("behaviours.leaf", "behaviours.skill_leaf")  # the bases' helpers, not leaves
APPROACH = "approach: {object: hole, waypoint: {frame: hole, p: [0, 0, 0.1]}"


def at(text: str, needle: str) -> tuple[int, int]:
    """1-based (line, column) of the first `needle` in `text`."""
    index = text.index(needle)
    return text.count("\n", 0, index) + 1, index - (text.rfind("\n", 0, index) + 1) + 1


def write(tmp_path: Path, text: str) -> tuple[Path, str]:
    text = textwrap.dedent(text)
    path = tmp_path / "t.yaml"
    path.write_text(text)
    return path, text


def flow_problems(tmp_path: Path, text: str) -> tuple[list[Problem], str]:
    path, text = write(tmp_path, text)
    return validate_tree(path, registry=REGISTRY), text


def only(found: list[Problem]) -> Problem:
    assert len(found) == 1, "\n".join(map(str, found))
    return found[0]


def test_every_leaf_that_touches_the_blackboard_declares_its_ports() -> None:
    for spec in REGISTRY:
        if not isinstance(spec, LeafSpec):
            continue
        own = [c for c in spec.cls.__mro__ if issubclass(c, Leaf) and c.__module__ not in BASES]
        source = "".join(inspect.getsource(c) for c in own)
        touches = ACCESS.search(source) is not None
        declares = bool(spec.cls.ports) or "ports_of" in source
        assert touches == declares, (
            f"{spec.name}: touches the blackboard {touches}, ports {declares}"
        )


def test_the_robot_free_leaves_access_exactly_their_bound_ports(tmp_path: Path) -> None:
    """The activity stream of a run records every key each leaf read and wrote (a script
    may read back what it wrote: not an input)."""
    path, _ = write(
        tmp_path,
        """\
        root:
          sequence:
            - set: {name: put, key: n, value: 1}
            - script: {name: add, code: "{m} := {n} + 1; {k} := {m}"}
            - script_condition: {name: cond, code: "{m} == 2"}
            - check: {name: cmp, key: k, equals: 2}
        """,
    )
    tree = compile_tree(path, registry=REGISTRY)
    py_trees.blackboard.Blackboard.enable_activity_stream()
    try:
        assert Runner(tree, rate=10).run().outcome == RunStatus.SUCCESS
        stream = py_trees.blackboard.Blackboard.activity_stream
        assert stream is not None
        used: dict[str, set[tuple[str, str]]] = {}
        for item in stream.data:
            kind = "input" if item.activity_type == "READ" else "output"
            used.setdefault(item.client_name, set()).add((kind, item.key))
    finally:
        py_trees.blackboard.Blackboard.disable_activity_stream()
    for leaf in tree.leaves():
        declared = {(b.port.direction, b.key) for b in tree.info(leaf).ports}
        own = {("input", key) for direction, key in declared if direction == "output"}
        assert declared <= used.get(leaf.path, set()) <= declared | own, leaf.path


def test_a_remapped_port_is_read_and_written_at_the_trees_key(tmp_path: Path) -> None:
    path, _ = write(
        tmp_path,
        f"""\
        root:
          sequence:
            - set: {{name: put, key: a, value: 3, ports: {{output: "{{/target/value}}"}}}}
            - check: {{name: same, key: b, equals: 3, ports: {{input: "{{/target/value}}"}}}}
            - {APPROACH}, ports: {{pose: "{{target_pose}}"}}}}
        """,
    )
    tree = compile_tree(path, registry=REGISTRY)
    result = Runner(tree, rate=10).run()
    # the approach fails without a robot, after both remapped leaves succeeded
    assert result.failure is not None and result.failure.path == "sequence/approach"
    board = py_trees.blackboard.Blackboard
    assert board.get("/target/value") == 3 and not board.exists("/a") and not board.exists("/b")
    approach = tree.find("sequence/approach")
    assert isinstance(approach, Approach)
    assert [(b.port.name, b.key, b.default) for b in tree.info(approach).ports] == [
        ("pose", "/target_pose", "/objects/hole/pose")
    ]
    board.set("/target_pose", "the remapped pose")
    assert approach.object_pose("hole") == "the remapped pose"  # the leaf's own read


def test_a_read_before_its_write_in_a_sequence(tmp_path: Path) -> None:
    found, text = flow_problems(
        tmp_path,
        """\
        root:
          sequence:
            - check: {name: early, key: flag, equals: true}
            - set: {key: flag, value: true}
            - check: {name: late, key: flag, equals: true}
        """,
    )
    p = only(found)
    assert (p.line, p.col) == at(text, "check: {name: early")
    assert p.path == "sequence/early"
    assert "'check' reads /flag (port 'input') before it is written on some path" in p.message
    assert "written by sequence/set, but not on every path" in p.hint


def test_a_fallback_path_that_skips_the_write(tmp_path: Path) -> None:
    found, text = flow_problems(
        tmp_path,
        """\
        root:
          sequence:
            - fallback:
                - succeed
                - set: {key: flag, value: true}
            - check: {key: flag, equals: true}
            - fallback:
                - sequence: [{set: {key: both, value: 1}}, fail]
                - set: {key: both, value: 2}
            - check: {name: fine, key: both, greater_than: 0}
            - check: {name: exists, key: never}
            - fallback: [{check: {key: n}}, {script: {code: "{n} := 0"}}]
            - script: {code: "{n} += 1"}
        """,
    )
    # `both` is written on every path; `exists` only asks whether `never` is set; `n` is set
    # either way the fallback succeeds (asked and found, or written)
    p = only(found)
    assert (p.line, p.col) == at(text, "check: {key: flag")


def test_an_input_nothing_writes_names_the_leaves_that_would(tmp_path: Path) -> None:
    found, text = flow_problems(tmp_path, f"root:\n  {APPROACH}}}\n")
    p = only(found)
    assert (p.line, p.col) == at(text, "approach")
    assert "reads /objects/hole/pose (port 'pose')" in p.message
    assert "nothing in the tree writes it" in p.hint
    assert "detect (pose)" in p.hint and "reset_scene (poses)" in p.hint


def test_constructs_pass_writes_as_they_run_their_children(tmp_path: Path) -> None:
    clean, _ = flow_problems(
        tmp_path,
        """\
        root:
          sequence:
            - reset_scene
            - APPROACH
            - parallel:
                success: all
                children: [{set: {key: x, value: 1}}, {set: {key: y, value: 2}}]
            - script_condition: {code: "{x} + {y} == 3"}
            - if_then_else: [{set: {key: z, value: 1}}, {check: {key: z, equals: 1}}]
            - precondition: {when: "{z} == 1", child: {script: {code: "{w} := {z}"}}}
            - switch:
                variable: w
                cases: [1]
                children: [{check: {key: w, equals: 1}}, succeed]
        """.replace("APPROACH", APPROACH + "}"),
    )
    assert clean == []
    found, text = flow_problems(
        tmp_path,
        """\
        root:
          sequence:
            - parallel:
                success: one
                children: [{set: {key: x, value: 1}}, {set: {key: y, value: 2}}]
            - precondition: {when: "{x} == 1", child: succeed}
        """,
    )
    p = only(found)  # with one success, either child may be the one that succeeded
    assert (p.line, p.col) == at(text, "precondition")
    assert "'precondition' reads /x (port 'when')" in p.message


def test_compiling_does_not_refuse_what_the_check_reports(tmp_path: Path) -> None:
    """A run fails there as before (the behaviour is unchanged); only validation says so."""
    path, _ = write(tmp_path, "root: {check: {key: flag, equals: true}}\n")
    result = Runner(compile_tree(path, registry=REGISTRY), rate=10).run()
    assert result.outcome == RunStatus.FAILURE
    assert result.failure is not None and "'flag' is not set" in result.failure.reason
    assert len(validate_tree(path, registry=REGISTRY)) == 1
    assert validate_tree(path, registry=REGISTRY, flow=False) == []


@pytest.mark.parametrize(
    ("ports", "needle", "message", "hint"),
    [
        ('{pos: "{x}"}', "pos:", "unknown port 'pos' for 'approach'", "did you mean 'pose'?"),
        ('{pose: "x"}', '"x"', "'approach' is remapped to 'x', not a blackboard key", "{target"),
        ('{pose: "{a.b}"}', '"{a.b}"', "is remapped to '{a.b}', not a blackboard key", ""),
        ("[pose]", "[pose]", "`ports` maps port names to blackboard keys, found a list", ""),
    ],
)  # fmt: skip
def test_a_bad_remapping_is_located(
    tmp_path: Path, ports: str, needle: str, message: str, hint: str
) -> None:
    found, text = flow_problems(tmp_path, f"root:\n  {APPROACH}, ports: {ports}}}\n")
    p = only(found)
    assert (p.line, p.col) == at(text, needle)
    assert message in p.message and hint in p.hint


def test_ports_that_cannot_be_remapped(tmp_path: Path) -> None:
    text = """\
        root:
          sequence:
            - reset_scene: {ports: {poses: "{p}"}}
            - wait: {seconds: 1, ports: {time: "{t}"}}
            - script: {code: "{a} := 1", ports: {a: "{b}"}}
        """
    found, text = flow_problems(tmp_path, text)
    assert [(p.line, p.col) for p in found] == [
        at(text, "poses:"),
        at(text, "time:"),
        at(text, "a: "),
    ]
    assert "port 'poses' of 'reset_scene' cannot be remapped: it outputs one key per object" in (
        found[0].message
    )
    assert found[1].message == "unknown port 'time' for 'wait'"
    assert found[1].hint == "'wait' reads and writes no blackboard key"
    assert "it outputs the key its text names" in found[2].message


def test_every_construct_declares_its_flow() -> None:
    assert all(c.flow is not None for c in REGISTRY.constructs())


SHIPPED = {  # every shipped top-level tree that needs a task, with the task it runs on
    "fan_cover": "fan_cover",
    "lego_stack": "lego_stack",
    "peg_insert": "peg_in_hole",
    "shelf_stock": "shelf_stock",
}


TREES = sorted((ROOT / "trees").glob("*.yaml"))


@pytest.mark.parametrize("tree", TREES, ids=lambda p: p.stem)
def test_every_shipped_tree_writes_what_it_reads_on_every_path(tree: Path) -> None:
    """The check over the trees users start from: a read before its write there is a path on
    which a shipped tree cannot do what it says (the spiral that seats a part writes the
    contact `seated` measures from, so the settle fallback judges that part too)."""
    from crux.problems import Problems
    from crux.task import load_task

    name = next((t for prefix, t in SHIPPED.items() if tree.stem.startswith(prefix)), None)
    task = None
    if name is not None:
        found = Problems()
        task, _ = load_task(name, found)
        assert task is not None, found
    problems = validate_tree(tree, registry=REGISTRY, task=task, task_file=name or "")
    assert problems == [], "\n".join(map(str, problems))
