"""Every YAML example in docs/trees.md loads and runs as the page says (or fails as shown)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml
from doc_blocks import fenced_blocks
from project import ROOT

from crux.compiler import compile_tree, validate_tree
from crux.problems import TreeInvalid
from crux.runner import Runner, RunStatus

DOC = ROOT / "docs" / "trees.md"


def blocks() -> list[tuple[str, dict[str, str], str]]:
    return fenced_blocks(DOC)


def test_the_page_has_examples_of_every_kind() -> None:
    yaml_blocks = [a for lang, a, _ in blocks() if lang == "yaml"]
    assert len(yaml_blocks) >= 10
    assert {a.get("check") for a in yaml_blocks} >= {None, "invalid"}
    assert {a.get("role") for a in yaml_blocks} >= {None, "task", "include"}
    assert any(a.get("run") == "failure" for a in yaml_blocks)


def test_every_example(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # problems then name files as the page shows them
    task = None
    ran = 0
    items = blocks()
    for i, (lang, attrs, body) in enumerate(items):
        if lang != "yaml":
            continue
        name = attrs.get("file", f"example_{i}.yaml")
        Path(name).write_text(body)
        role = attrs.get("role")
        if role == "task":
            task = yaml.safe_load(body)
            continue
        if role == "include":
            continue
        if attrs.get("check") == "invalid":
            with pytest.raises(TreeInvalid) as err:
                compile_tree(name, task=task, task_file="task.yaml")
            lang_next, _attrs, expected = items[i + 1]
            assert lang_next == "text", f"{name}: an invalid example is followed by its output"
            assert str(err.value).splitlines() == expected.strip().splitlines()
            continue
        if attrs.get("check") == "flow":  # it compiles; validation reports its dataflow
            lang_next, _attrs, expected = items[i + 1]
            found = validate_tree(name, task=task, task_file="task.yaml")
            assert [str(p) for p in found] == expected.strip().splitlines()
        tree = compile_tree(name, task=task, task_file="task.yaml")
        result = Runner(tree, rate=15, max_ticks=2000).run()
        assert result.outcome == RunStatus(attrs.get("run", "success")), (name, result.failure)
        ran += 1
    assert ran >= 8


def test_the_leaf_example_registers_and_runs(tmp_path: Path) -> None:
    """The page's Python leaf, imported in a fresh interpreter so its name stays local."""
    code = next(body for lang, _a, body in blocks() if lang == "python")
    (tmp_path / "doc_press.py").write_text(code)
    (tmp_path / "t.yaml").write_text(
        "root:\n  reactive_fallback:\n    - check: {key: stop}\n    - press: {seconds: 0.3}\n"
    )
    (tmp_path / "drive.py").write_text(
        textwrap.dedent(
            """
            import doc_press  # registers `press` through @leaf
            import py_trees
            from crux.compiler import compile_tree, validate_tree
            from crux.runner import Runner

            done = Runner(compile_tree("t.yaml"), rate=10).run()
            runner = Runner(compile_tree("t.yaml"), rate=10)
            runner.tick()
            py_trees.blackboard.Blackboard.set("/stop", True)
            runner.tick()
            halted = py_trees.blackboard.Blackboard.get("/press/halted")
            print(done.outcome.value, done.ticks, halted)
            """
        )
    )
    out = subprocess.run(
        [sys.executable, "drive.py"], cwd=tmp_path, capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["success", "4", "True"]
