"""`crux schema [--kind tree|task|variant|cell] [-o FILE]`, `crux schema --write`: JSON Schemas
for editors' YAML language servers (the modelines in tree and variant files point at the
committed `schemas/*.schema.json`, which `--write` regenerates)."""

from __future__ import annotations

import json
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from behaviours.registry import load_registry
from crux.schema import schema_of, shipped_schemas


class Kind(StrEnum):
    tree = "tree"
    task = "task"
    variant = "variant"
    cell = "cell"


def schema(
    output: Annotated[Path | None, typer.Option("--output", "-o", help="write here")] = None,
    kind: Annotated[Kind, typer.Option("--kind", "-k", help="which file kind")] = Kind.tree,
    write: Annotated[
        bool, typer.Option(help="rewrite the committed schemas/ (every kind, no plugins)")
    ] = False,
) -> None:
    """Print the JSON Schema of tree files (from the node registry, plugins included), task
    specs, variant files or cell files; --write: every kind into schemas/ (the project's own
    leaves: what the files' modelines point at)."""
    if write:
        for path, content in shipped_schemas(load_registry(plugins=False)).items():
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(content)
            typer.echo(f"wrote {path}", err=True)
        return
    text = json.dumps(schema_of(kind.value, load_registry()), indent=2) + "\n"
    if output is None:
        typer.echo(text, nl=False)
    else:
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text(text)
        typer.echo(f"wrote {output}", err=True)
