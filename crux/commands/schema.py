"""`crux schema [--kind tree|task|variant|cell] [-o FILE]`: JSON Schemas for editors' YAML
language servers (the modeline in tree files points at `build/tree.schema.json`)."""

from __future__ import annotations

import json
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from behaviours.registry import load_registry
from crux.schema import schema_of


class Kind(StrEnum):
    tree = "tree"
    task = "task"
    variant = "variant"
    cell = "cell"


def schema(
    output: Annotated[Path | None, typer.Option("--output", "-o", help="write here")] = None,
    kind: Annotated[Kind, typer.Option("--kind", "-k", help="which file kind")] = Kind.tree,
) -> None:
    """Print the JSON Schema of tree files (from the node registry, plugins included), task
    specs, variant files or cell files."""
    text = json.dumps(schema_of(kind.value, load_registry()), indent=2) + "\n"
    if output is None:
        typer.echo(text, nl=False)
    else:
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text(text)
        typer.echo(f"wrote {output}", err=True)
