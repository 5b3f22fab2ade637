"""`crux validate FILE... [--cell CELL]`: every problem of every file (trees, a cell file),
exit 2 if there is any."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from crux.cell_file import cell_path, load_cell
from crux.commands.loading import (
    EXIT_INVALID,
    CellOption,
    ParamOption,
    TaskOption,
    VariantOption,
    load_spec,
    parse_params,
    report,
)
from crux.compiler import validate_tree
from crux.problems import Problems


def validate(
    files: Annotated[list[Path] | None, typer.Argument(help="tree files to check")] = None,
    task: TaskOption = None,
    variant: VariantOption = None,
    param: ParamOption = None,
    cell: CellOption = None,
) -> None:
    """Check tree files without running them: syntax, nodes, params, references, includes
    (and, with --variant, the variant's overlay and substitutions; with --cell, a cell file)."""
    files = files or []
    if not files and cell is None:
        raise typer.BadParameter("name a tree file, or a cell file with --cell")
    problems = Problems()
    if cell is not None and load_cell(cell, problems) is not None:
        typer.echo(f"{cell_path(cell)}: ok")
    spec, task_file, chosen = load_spec(task, variant, problems, keep_invalid=True)
    task_ok = not problems
    params = parse_params(param)
    if spec is not None or task is None:  # also against a task with problems: all at once
        for file in files:
            found = validate_tree(
                file, task=spec, task_file=task_file, params=params, variant=chosen
            )
            problems.extend(found)
            if not found and task_ok:
                typer.echo(f"{file}: ok")
    if problems:
        report(problems)
        raise typer.Exit(EXIT_INVALID)
