"""`crux demo record TASK`: records the task's demonstration (`crux.demo`) and says what it
wrote."""

from __future__ import annotations

from typing import Annotated

import typer

from crux.commands.loading import EXIT_INVALID, report, require_rendering
from crux.demo import record
from crux.problems import Problems
from crux.task import load_task, parse_task, task_path

app = typer.Typer(no_args_is_help=True, add_completion=False, help="Record demonstrations.")


@app.command("record")
def record_command(
    task: Annotated[str, typer.Argument(help="task name (tasks/NAME/task.yaml) or file")],
) -> None:
    """Record the scripted ground-truth demonstration of TASK and derive its waypoints."""
    problems = Problems()
    data, _ = load_task(task, problems, check_files=False)
    if data is None:
        report(problems)
        raise typer.Exit(EXIT_INVALID)
    spec = parse_task(data)
    if spec.scene is None:
        typer.echo(f"task '{spec.task}' has no simulated scene to record in", err=True)
        raise typer.Exit(EXIT_INVALID)
    require_rendering()
    summary = record(task_path(task).parent, spec)
    typer.echo(
        f"recorded {summary['steps']} steps ({', '.join(summary['phases'])}); "
        f"press force {summary['press_force']} N (peak {summary['peak_press_force']} N); "
        f"waypoints in {spec.demonstration.dir}"
    )
