"""`crux schema`: the JSON Schema of tree files, for editors' YAML language servers."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from behaviours.registry import load_registry
from crux.schema import tree_schema


def schema(
    output: Annotated[Path | None, typer.Option("--output", "-o", help="write here")] = None,
) -> None:
    """Print the tree-file JSON Schema generated from the node registry."""
    text = json.dumps(tree_schema(load_registry()), indent=2) + "\n"
    if output is None:
        typer.echo(text, nl=False)
    else:
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text(text)
        typer.echo(f"wrote {output}", err=True)
