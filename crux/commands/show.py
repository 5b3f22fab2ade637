"""`crux show TREE --format ascii|dot|svg|png [-o FILE]`: render a validated tree, with
the blackboard keys each node reads and writes (text) or their edges (the drawings)."""

from __future__ import annotations

import sys
from enum import StrEnum
from pathlib import Path
from typing import Annotated, cast

import typer

from crux.commands.loading import (
    ParamOption,
    TaskOption,
    VariantOption,
    load,
    no_task_named,
    task_named_after,
)
from crux.compiler import CompiledTree
from crux.render import dot_graph, text_tree


class Format(StrEnum):
    ascii = "ascii"
    dot = "dot"
    svg = "svg"
    png = "png"


def render(tree: CompiledTree, fmt: Format) -> bytes:
    """The tree drawn in `fmt`; svg and png go through Graphviz `dot`."""
    if fmt == Format.ascii:
        return text_tree(tree).encode()
    graph = dot_graph(tree)
    if fmt == Format.dot:
        return graph.to_string().encode()
    data = graph.create(format=fmt.value)  # runs Graphviz `dot`; bytes, whatever pydot's hints say
    return cast(bytes, data)


def show(
    tree: Annotated[Path, typer.Argument(help="tree file")],
    fmt: Annotated[Format, typer.Option("--format", "-f", help="output format")] = Format.ascii,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="write here")] = None,
    task: TaskOption = None,
    variant: VariantOption = None,
    param: ParamOption = None,
) -> None:
    """Draw a tree (validated first) as text, Graphviz dot, SVG or PNG; without --task,
    against the task it is named after, as `crux collect` takes it."""
    if task is None:
        task = task_named_after(tree)
    compiled = load(tree, task, param, variant=variant, no_task_hint=no_task_named(tree))
    data = render(compiled, fmt)
    if output is not None:
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_bytes(data)
        typer.echo(f"wrote {output} ({len(data)} bytes)", err=True)
    elif fmt == Format.png and sys.stdout.isatty():
        raise typer.BadParameter("PNG is binary: give -o FILE", param_hint="--output")
    else:
        sys.stdout.buffer.write(data)
        sys.stdout.flush()
