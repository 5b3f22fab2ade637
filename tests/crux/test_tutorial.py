"""docs/tutorial.md as written: its files and its fast steps (scene view, demonstration, the
MP & PE tree validated, shown and evaluated, a collection), run in a folder laid out like the
checkout, with one episode and one trial where the page asks for more. The training, learned
tree and its evaluation (`test=slow` blocks) need a dozen episodes first and are not run."""

from __future__ import annotations

import json
import re
import shlex
import shutil
import subprocess
from pathlib import Path

import pytest
from doc_blocks import fenced_blocks
from project import ROOT
from typer.testing import CliRunner

from crux.cli import app

DOC = ROOT / "docs" / "tutorial.md"
SHORTER = {"--episodes 12": "--episodes 1", "--trials 2": "--trials 1"}


def blocks() -> list[tuple[str, dict[str, str], str]]:
    return fenced_blocks(DOC)


def test_the_page_writes_its_files_and_runs_its_steps() -> None:
    kinds = {(lang, a.get("test") or a.get("file")) for lang, a, _ in blocks()}
    assert {("sh", "fast"), ("sh", "slow"), ("yaml", "tasks/peg_far/task.yaml")} <= kinds


def test_the_files_modelines_point_at_the_committed_schemas() -> None:
    # a file copied from the page completes in an editor before any build (docs/authoring.md)
    modelines = 0
    for lang, attrs, body in blocks():
        found = re.match(r"# yaml-language-server: \$schema=(\S+)", body)
        if lang == "yaml" and "file" in attrs and found:
            schema = ((ROOT / attrs["file"]).parent / found[1]).resolve()
            assert schema.parent == ROOT / "schemas" and schema.is_file(), (attrs["file"], schema)
            modelines += 1
    assert modelines


def test_the_fast_steps_work_as_written(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # the checkout as the page uses it: the shipped subtrees and peg trees (copied: includes
    # stay inside the tree's folder), sim/ for the task's robot description
    shutil.copytree(ROOT / "trees" / "subtrees", tmp_path / "trees" / "subtrees")
    for tree in (ROOT / "trees").glob("peg_insert*.yaml"):
        shutil.copy(tree, tmp_path / "trees")
    (tmp_path / "sim").symlink_to(ROOT / "sim")
    monkeypatch.chdir(tmp_path)
    ran: list[str] = []
    for lang, attrs, body in blocks():
        if lang == "yaml" and "file" in attrs:
            Path(attrs["file"]).parent.mkdir(parents=True, exist_ok=True)
            Path(attrs["file"]).write_text(body)
        if lang != "sh" or attrs.get("test") != "fast":
            continue
        for line in body.splitlines():
            for long, short in SHORTER.items():
                line = line.replace(long, short)
            if line.startswith("crux "):
                done = CliRunner().invoke(app, shlex.split(line)[1:])
                assert done.exit_code == 0, (line, done.output, done.exception)
            else:
                subprocess.run(["bash", "-c", line], check=True, timeout=60)
            ran.append(line)
    assert any(line.startswith("crux collect") for line in ran)
    assert Path("peg_in_hole.png").read_bytes()[:4] == b"\x89PNG"
    assert Path("tasks/peg_far/demo/waypoints.yaml").is_file()
    assert sorted(p.name for p in Path("tasks/peg_far/meshes").iterdir()) == ["hole.stl", "peg.stl"]
    assert Path("peg_far_mppe.png").read_bytes()[:4] == b"\x89PNG"
    results = json.loads(Path("runs/peg_far_mppe/results.json").read_text())
    assert results["summary"]["success"] == 1  # the moved hole: MP & PE inserts at seed 0
    assert len(list(Path("data").rglob("episodes/*.hdf5"))) == 1  # the one episode, on disk
