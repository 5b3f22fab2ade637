"""`crux robot check --cell FILE`: each device of a cell read once (`crux.robot_check`); exit 2
naming every device that did not answer and why."""

from __future__ import annotations

from typing import Annotated

import typer

from crux.cell_file import CellFile, load_cell
from crux.commands.loading import EXIT_INVALID, report
from crux.problems import Problems

app = typer.Typer(no_args_is_help=True, add_completion=False, help="Bring up a robot cell.")

CellArgument = Annotated[
    str, typer.Option("--cell", help="cell file (cells/*.yaml, or NAME for cells/NAME.yaml)")
]


def cell_or_exit(spec: str) -> CellFile:
    """The validated cell file, or exit 2 after printing every problem."""
    problems = Problems()
    cell = load_cell(spec, problems)
    if cell is None:
        report(problems)
        raise typer.Exit(EXIT_INVALID)
    return cell


@app.command("check")
def check_command(cell: CellArgument) -> None:
    """Read every device of the cell once (robot, gripper, F/T sensor, camera); nothing moves."""
    from crux.robot_check import check_cell

    reports = check_cell(cell_or_exit(cell))
    width = max(len(r.device) for r in reports)
    for r in reports:
        typer.echo(f"{r.device:<{width}}  {'ok' if r.ok else 'FAILED':<6}  {r.detail}")
    failed = [r.device for r in reports if not r.ok]
    if failed:
        typer.echo(f"not ready: {', '.join(failed)}", err=True)
        raise typer.Exit(EXIT_INVALID)
