"""Every validation error class, with its exact line and column, collected in one pass.

Expected positions are computed from the YAML text itself (`at(text, needle)`: where the
offending token starts), never copied from the validator's output.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

import pytest

from crux.compiler import compile_tree, validate_tree
from crux.problems import Problem, TreeInvalid


def at(text: str, needle: str, nth: int = 0) -> tuple[int, int]:
    """1-based (line, column) of the nth occurrence of `needle` in `text`."""
    index = -1
    for _ in range(nth + 1):
        index = text.index(needle, index + 1)
    line = text.count("\n", 0, index) + 1
    col = index - (text.rfind("\n", 0, index) + 1) + 1
    return line, col


def problems(tmp_path: Path, text: str, name: str = "t.yaml", **kwargs: Any) -> list[Problem]:
    (tmp_path / name).write_text(text)
    return validate_tree(tmp_path / name, **kwargs)


def only(found: list[Problem]) -> Problem:
    assert len(found) == 1, "\n".join(map(str, found))
    return found[0]


def where(p: Problem) -> tuple[int, int]:
    return p.line, p.col


def test_yaml_syntax_error(tmp_path: Path) -> None:
    text = "root:\n  sequence:\n    - log: {message: hi\n    - succeed\n"
    p = only(problems(tmp_path, text))
    # in a flow mapping "hi - succeed" is one plain scalar: the parser fails at the end of
    # the file and names where the unclosed mapping opened
    assert p.message.startswith("YAML syntax error")
    assert p.file.endswith("t.yaml")
    assert where(p) == (5, 1)
    opened = at(text, "{message")
    assert f"flow mapping opened at {opened[0]}:{opened[1]}" in p.message


def test_unknown_node_type_with_did_you_mean_and_nested_problems_still_found(
    tmp_path: Path,
) -> None:
    text = textwrap.dedent(
        """\
        root:
          sequance:
            children:
              - wiat: {seconds: 1}
        """
    )
    found = problems(tmp_path, text)
    assert [where(p) for p in found] == [at(text, "sequance"), at(text, "wiat")]
    assert found[0].message == "unknown node type 'sequance'"
    assert found[0].hint == "did you mean 'sequence'?"
    assert found[1].hint == "did you mean 'wait'?"
    assert found[1].path == "sequance/wiat"


def test_unknown_param_with_did_you_mean(tmp_path: Path) -> None:
    text = "root:\n  wait: {secnds: 1}\n"
    found = problems(tmp_path, text)
    unknown = next(p for p in found if "unknown param" in p.message)
    assert where(unknown) == at(text, "secnds")
    assert unknown.message == "unknown param 'secnds' for 'wait'"
    assert unknown.hint == "did you mean 'seconds'?"
    missing = next(p for p in found if "needs param" in p.message)
    assert where(missing) == at(text, "wait")


def test_wrong_type_and_out_of_range_values(tmp_path: Path) -> None:
    text = textwrap.dedent(
        """\
        root:
          sequence:
            - wait: {seconds: soon}
            - retry: {attempts: 0, child: succeed}
            - running: {ticks: 3, then: maybe}
        """
    )
    found = problems(tmp_path, text)
    assert [where(p) for p in found] == [at(text, "soon"), at(text, "0"), at(text, "maybe")]
    assert found[0].message.startswith("param 'seconds': Input should be a valid number")
    assert "greater than or equal to 1" in found[1].message
    assert found[1].path == "sequence/retry"
    assert "'success' or 'failure'" in found[2].message


def test_missing_required_param(tmp_path: Path) -> None:
    text = "root:\n  sequence:\n    - log: {level: info}\n"
    p = only(problems(tmp_path, text))
    assert where(p) == at(text, "log")
    assert p.message == "'log' needs param 'message'"


def test_wrong_child_counts(tmp_path: Path) -> None:
    text = textwrap.dedent(
        """\
        root:
          sequence:
            - retry: {attempts: 2}
            - inverter: {children: [succeed, fail]}
            - fallback: {children: []}
            - timeout: {seconds: 1, child: [succeed, succeed]}
            - guard: {child: succeed}
        """
    )
    found = problems(tmp_path, text)
    messages = {(p.line, p.col): p.message for p in found}
    assert messages[at(text, "retry")] == "'retry' needs a `child`"
    assert (
        messages[at(text, "children")]
        == "'inverter' takes `child` (exactly one node), not `children`"
    )
    assert messages[at(text, "inverter")] == "'inverter' needs a `child`"
    assert messages[at(text, "[]")] == "'fallback' needs at least one child"
    assert messages[at(text, "[succeed, succeed]")] == "`child` is one node, found a list of 2"
    assert messages[at(text, "guard")] == "'guard' needs a `condition`"
    assert len(found) == 6


def test_bt_cpp_constructs_check_children_and_config(tmp_path: Path) -> None:
    """sequence_with_memory, parallel_all and parallel's `decide` are validated like the rest."""
    text = textwrap.dedent(
        """\
        root:
          sequence_with_memory:
            - sequence_with_memory: {children: []}
            - parallel_all: {failure: 3, children: [succeed, fail]}
            - parallel_all: {success: 1, children: [succeed]}
            - parallel: {decide: later, children: [succeed]}
        """
    )
    found = problems(tmp_path, text)
    messages = {(p.line, p.col): p.message for p in found}
    assert messages[at(text, "[]")] == "'sequence_with_memory' needs at least one child"
    assert messages[at(text, "3")] == "`failure` threshold 3 is outside 1..2 (the children)"
    assert messages[at(text, "success")].startswith("unknown param 'success' for 'parallel_all'")
    assert messages[at(text, "later")].startswith("param 'decide': Input should be 'each_child'")
    assert len(found) == 4


def test_guard_condition_must_be_a_leaf(tmp_path: Path) -> None:
    text = "root:\n  guard:\n    condition: {sequence: [succeed]}\n    child: succeed\n"
    p = only(problems(tmp_path, text))
    assert where(p) == at(text, "{sequence")
    assert "must be a leaf" in p.message


def test_unresolved_references(tmp_path: Path) -> None:
    text = textwrap.dedent(
        """\
        params: {speed: {default: 0.1}}
        root:
          sequence:
            - wait: {seconds: "${task.waypoints.pre_insert.t}"}
            - log: {message: "at ${params.sped} m/s"}
            - log: {message: "${object.name}"}
        """
    )
    task = {"waypoints": {"preinsert": {"t": 1.0}}}
    found = problems(tmp_path, text, task=task, task_file="task.yaml")
    assert [where(p) for p in found] == [
        at(text, "${task"),
        at(text, "${params"),
        at(text, "${object"),
    ]
    assert found[0].message == "task spec task.yaml has no 'pre_insert' in 'task.waypoints'"
    assert found[0].hint == "did you mean 'preinsert'?"
    assert found[1].message == "this tree's params has no 'sped' in 'params'"
    assert found[1].hint == "did you mean 'speed'?"
    assert "bad reference" in found[2].message


def test_task_reference_without_a_task(tmp_path: Path) -> None:
    text = "root:\n  wait: {seconds: '${task.settle}'}\n"
    p = only(problems(tmp_path, text))
    assert p.message == "'${task.settle}' needs a task spec, but none was given"
    assert p.hint == "pass --task TASK"


def test_include_cycle(tmp_path: Path) -> None:
    (tmp_path / "b.yaml").write_text("root:\n  subtree: {file: a.yaml}\n")
    text = "root:\n  sequence:\n    - subtree: {file: b.yaml}\n"
    found = problems(tmp_path, text, name="a.yaml")
    p = only(found)
    assert p.file.endswith("b.yaml") and (p.line, p.col) == (2, 19)
    assert p.message.startswith("include cycle: ")
    assert p.message.endswith(
        "a.yaml -> " + str(tmp_path / "b.yaml") + " -> " + str(tmp_path / "a.yaml")
    )


def test_missing_subtree_file_and_subtree_params(tmp_path: Path) -> None:
    (tmp_path / "place.yaml").write_text("params: {target: {}}\nroot: succeed\n")
    text = textwrap.dedent(
        """\
        root:
          sequence:
            - subtree: {file: plce.yaml}
            - subtree: {file: place.yaml}
            - subtree: {file: place.yaml, params: {target: a, traget: b}}
        """
    )
    found = problems(tmp_path, text)
    assert [where(p) for p in found] == [
        at(text, "plce.yaml"),
        at(text, "subtree", 1),
        at(text, "traget"),
    ]
    assert found[0].message.startswith("no such tree file 'plce.yaml'")
    assert found[0].hint == "did you mean 'place'?"
    assert found[1].message.endswith("needs param 'target'")
    assert found[2].hint == "did you mean 'target'?"


def test_duplicate_node_names(tmp_path: Path) -> None:
    text = textwrap.dedent(
        """\
        root:
          sequence:
            - wait: {name: settle, seconds: 1}
            - succeed
            - wait: {name: settle, seconds: 2}
        """
    )
    p = only(problems(tmp_path, text))
    assert where(p) == at(text, "settle", 1)
    assert p.message == f"duplicate node name 'settle' (first on line {at(text, 'settle')[0]})"
    assert p.path == "sequence/settle"


def test_names_must_be_plain_path_segments(tmp_path: Path) -> None:
    text = 'root:\n  sequence:\n    name: "pick: brick"\n    children:\n      - fail: {name: a/b}\n'
    found = problems(tmp_path, text)
    assert [where(p) for p in found] == [at(text, '"pick'), at(text, "a/b")]
    assert all("`name` must be letters, digits" in p.message for p in found)


def test_unnamed_siblings_of_one_type_are_numbered_not_duplicates(tmp_path: Path) -> None:
    (tmp_path / "t.yaml").write_text("root: {sequence: [succeed, succeed, fail]}\n")
    t = compile_tree(tmp_path / "t.yaml")
    assert [i.path for i in t.nodes.values()] == [
        "sequence/succeed_1",
        "sequence/succeed_2",
        "sequence/fail",
        "sequence",
    ]


def test_tags_that_would_construct_objects_are_rejected_not_executed(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    text = textwrap.dedent(
        f"""\
        root:
          sequence:
            - log: {{message: !!python/object/apply:os.system ["touch {marker}"]}}
            - log: {{message: !secret token}}
        """
    )
    found = problems(tmp_path, text)
    tags = [p for p in found if p.message.startswith("tag ")]
    assert [where(p) for p in tags] == [at(text, "!!python"), at(text, "!secret")]
    assert "!!python/object/apply:os.system" in tags[0].message
    assert not marker.exists()


def test_non_string_and_merge_keys_are_rejected(tmp_path: Path) -> None:
    text = "base: &b {seconds: 1}\nroot:\n  wait: {<<: *b}\n"
    p = only(problems(tmp_path, text))
    assert where(p) == at(text, "<<")
    assert p.message == "merge keys (<<) are not allowed in trees"
    text = "root:\n  sequence:\n    - {? [x] : 1}\n"
    p = only(problems(tmp_path, text))
    assert (where(p), p.message) == (at(text, "[x]"), "non-string keys are not allowed in trees")


def test_duplicate_keys_and_top_level_mistakes(tmp_path: Path) -> None:
    text = "tree: t\nroot: succeed\nsequence: [succeed]\nparms: {}\nroot: fail\n"
    found = problems(tmp_path, text)
    by_pos = {where(p): p for p in found}
    assert by_pos[at(text, "root", 1)].message == "duplicate key 'root' (first on line 2)"
    assert by_pos[at(text, "sequence")].hint == "put it under root:"
    assert by_pos[at(text, "parms")].hint == "did you mean 'params'?"


def test_node_shape_errors(tmp_path: Path) -> None:
    text = "root:\n  sequence:\n    - {log: {message: a}, wait: {seconds: 1}}\n    - 42\n"
    found = problems(tmp_path, text)
    assert [where(p) for p in found] == [at(text, "{log"), at(text, "42")]
    assert found[0].message == "a node is a mapping with one key, its type; found keys log, wait"


def test_every_problem_is_reported_in_one_pass_sorted_by_position(tmp_path: Path) -> None:
    text = textwrap.dedent(
        """\
        root:
          sequence:
            - wait: {seconds: -1}
            - lgo: {message: hi}
            - retry: {attempts: 2}
            - check: {key: "bad key"}
        """
    )
    (tmp_path / "t.yaml").write_text(text)
    with pytest.raises(TreeInvalid) as err:
        compile_tree(tmp_path / "t.yaml")
    lines = [p.line for p in err.value.problems]
    assert lines == [3, 4, 5, 6]
    line, col = at(text, "-1")
    first = str(err.value).splitlines()[0]
    assert first == (
        f"{tmp_path / 't.yaml'}:{line}:{col}: param 'seconds': Input should be greater than or"
        " equal to 0, got -1 [at sequence/wait]"
    )


def test_task_spec_problems_are_located_too(tmp_path: Path) -> None:
    from crux.problems import Problems
    from crux.task import load_task

    (tmp_path / "task.yaml").write_text("objects: [brick\n")
    found = Problems()
    spec, shown = load_task(str(tmp_path / "task.yaml"), found)
    assert spec is None
    assert only(found).message.startswith("YAML syntax error")
    missing = Problems()
    load_task("no_such_task", missing)
    assert only(missing).message.startswith("no task spec 'no_such_task'")
