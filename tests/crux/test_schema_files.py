"""Editor support out of the box: the committed schemas/ are what `crux schema --write`
writes today, every modeline points at one of them, and the tree schema lists each node type
once (yaml-language-server completed `sequence` and `node.sequence` for every type)."""

from __future__ import annotations

import re
from pathlib import Path

import jsonschema
import pytest
from project import ROOT
from typer.testing import CliRunner

from behaviours.registry import load_registry
from crux.cli import app
from crux.schema import SCHEMA_DIR, schema_of, shipped_schemas

MODELINE = re.compile(r"^# yaml-language-server: \$schema=(\S+)$")


def test_the_committed_schemas_are_current() -> None:
    for path, content in shipped_schemas(load_registry(plugins=False)).items():
        committed = ROOT / path
        assert committed.is_file() and committed.read_text() == content, (
            f"{path} is stale: run `.venv/bin/crux schema --write` and commit schemas/"
        )
    assert sorted(p.name for p in (ROOT / SCHEMA_DIR).iterdir()) == sorted(
        p.name for p in shipped_schemas(load_registry(plugins=False))
    )


def test_every_modeline_points_at_a_committed_schema() -> None:
    files = [p for d in ("trees", "tasks", "cells") for p in sorted((ROOT / d).rglob("*.yaml"))]
    pointed = set()
    for file in files:
        match = MODELINE.match(file.read_text().split("\n", 1)[0])
        if match is None:
            continue
        target = (file.parent / match.group(1)).resolve()
        assert target.parent == (ROOT / SCHEMA_DIR).resolve() and target.is_file(), file
        pointed.add(target.name)
    assert {"tree.schema.json", "variant.schema.json"} <= pointed


def test_the_tree_schema_names_each_node_type_once() -> None:
    registry = load_registry(plugins=False)
    schema = schema_of("tree", registry)
    node = schema["$defs"]["node"]
    types, one_key = node["anyOf"][0]["allOf"]
    assert list(types["properties"]) == [spec.name for spec in registry]  # each once
    assert one_key == {"minProperties": 1, "maxProperties": 1}
    bare = node["anyOf"][1]["enum"]
    assert "succeed" in bare and "sequence" not in bare  # leaves without required params
    # no definition named after a node type: the language server labels items by it
    assert not [d for d in schema["$defs"] if d.startswith("node.") or d in types["properties"]]
    check = jsonschema.Draft202012Validator(schema)
    assert not list(check.iter_errors({"root": {"sequence": ["succeed", {"succeed": None}]}}))
    for wrong in (
        {"root": {"sequence": [], "fallback": []}},  # two types in one node
        {"root": {}},
        {"root": "sequence"},  # a construct needs its children
    ):
        assert list(check.iter_errors(wrong)), wrong


def test_crux_schema_write_writes_every_kind(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, ["schema", "--write"])
    assert result.exit_code == 0, result.output
    written = sorted(p.name for p in (tmp_path / "schemas").iterdir())
    assert written == sorted(p.name for p in (ROOT / SCHEMA_DIR).iterdir())
