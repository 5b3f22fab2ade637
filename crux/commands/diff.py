"""`crux diff TREE --task T --variant A [--variant B]`: what a variant changes, effectively.

Both sides are loaded and compiled exactly as `crux run` would (overlay merged, references
resolved, substitutions applied), then compared: task spec values that differ, nodes that a
rule substituted, nodes only one side has, and node params whose resolved values differ.
With one `--variant` the other side is the task without a variant. Exit codes follow
diff(1): 0 no differences, 1 differences, 2 something is invalid.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

import typer

from crux.commands.loading import EXIT_INVALID, ParamOption, load_spec, parse_params, report
from crux.compiler import CompiledTree, NodeInfo, compile_tree
from crux.problems import Problems, TreeInvalid

BASE = "(no variant)"


def flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    """Dotted keys to leaf values (lists are values); file names shown relative to cwd."""
    if isinstance(data, dict) and data:
        out: dict[str, Any] = {}
        for key, value in data.items():
            out.update(flatten(value, f"{prefix}.{key}" if prefix else str(key)))
        return out
    if isinstance(data, str) and os.path.isabs(data):
        data = os.path.relpath(data)
    return {prefix: data}


def _side(
    tree: Path, task: str, variant: str | None, params: dict[str, Any]
) -> tuple[dict[str, Any], CompiledTree]:
    problems = Problems()
    spec, task_file, chosen = load_spec(task, variant, problems)
    if spec is None:
        report(problems)
        raise typer.Exit(EXIT_INVALID)
    try:
        compiled = compile_tree(tree, task=spec, task_file=task_file, params=params, variant=chosen)
    except TreeInvalid as err:
        report(err.problems)
        raise typer.Exit(EXIT_INVALID) from None
    return spec, compiled


def task_lines(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    fa, fb = flatten(a), flatten(b)
    missing = "(unset)"
    return [
        f"  {key}: {fa.get(key, missing)!r} -> {fb.get(key, missing)!r}"
        for key in sorted(fa.keys() | fb.keys())
        if repr(fa.get(key, missing)) != repr(fb.get(key, missing))
    ]


def node_lines(a: CompiledTree, b: CompiledTree) -> list[str]:
    na = {i.path: i for i in a.nodes.values()}
    nb = {i.path: i for i in b.nodes.values()}
    order = [*na, *(p for p in nb if p not in na)]
    lines: list[str] = []
    for path in order:
        x, y = na.get(path), nb.get(path)
        if x is None or y is None:
            sign, info = ("+", y) if x is None else ("-", x)
            assert info is not None
            lines.append(f"{sign} {path}: {info.type}{_origin(info)}")
            continue
        if (x.type, x.replaced) != (y.type, y.replaced):
            lines.append(f"~ {path}: {x.type}{_origin(x)} -> {y.type}{_origin(y)}")
            continue
        for key in sorted(x.params.keys() | y.params.keys()):
            va, vb = x.params.get(key, "(default)"), y.params.get(key, "(default)")
            if repr(va) != repr(vb):
                lines.append(f"~ {path}.{key}: {va!r} -> {vb!r}")
    return lines


def _origin(info: NodeInfo) -> str:
    """Where a substituted node came from (nothing for a node of the tree itself)."""
    if not info.replaced:
        return ""
    return f" (substituted for {info.replaced} by {info.file}:{info.line})"


def diff(
    tree: Annotated[Path, typer.Argument(help="tree file")],
    task: Annotated[str, typer.Option("--task", "-t", help="task spec: a file or NAME")],
    variant: Annotated[
        list[str],
        typer.Option("--variant", "-V", help="variant NAME or file; give one or two"),
    ],
    param: ParamOption = None,
) -> None:
    """Print the effective differences between two variants of a task on one tree (or one
    variant and none): task spec values, substituted nodes, resolved node params."""
    if not 1 <= len(variant) <= 2:
        raise typer.BadParameter("give one or two variants", param_hint="--variant")
    names: list[str | None] = [None, *variant] if len(variant) == 1 else list(variant)
    params = parse_params(param)
    (ta, ca), (tb, cb) = (_side(tree, task, n, params) for n in names)
    label = [n or BASE for n in names]
    typer.echo(f"--- {label[0]}\n+++ {label[1]}")
    spec, nodes = task_lines(ta, tb), node_lines(ca, cb)
    typer.echo(f"task spec: {len(spec)} difference(s)")
    for line in spec:
        typer.echo(line)
    typer.echo(f"nodes of {ca.name}: {len(nodes)} difference(s)")
    for line in nodes:
        typer.echo(f"  {line}")
    if spec or nodes:
        raise typer.Exit(1)
