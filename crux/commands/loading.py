"""What `validate`, `run` and `show` share: task and param options, loading with exit 2."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
import yaml

from behaviours.context import RunContext
from crux.compiler import CompiledTree, compile_tree
from crux.problems import Problems, TreeInvalid
from crux.task import load_task

EXIT_INVALID = 2

TaskOption = Annotated[
    str | None,
    typer.Option("--task", "-t", help="task spec: a YAML file, or NAME for tasks/NAME/task.yaml"),
]
ParamOption = Annotated[
    list[str] | None,
    typer.Option("--param", "-p", help="tree param as NAME=VALUE (VALUE is YAML); repeatable"),
]


def parse_params(items: list[str] | None) -> dict[str, Any]:
    params: dict[str, Any] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise typer.BadParameter(f"'{item}' is not NAME=VALUE", param_hint="--param")
        params[name] = yaml.safe_load(text) if text else ""
    return params


def report(problems: list[Any]) -> None:
    for problem in problems:
        typer.echo(str(problem), err=True)
    typer.echo(f"{len(problems)} problem(s)", err=True)


def load(
    tree: Path, task: str | None, params: list[str] | None, context: RunContext | None = None
) -> CompiledTree:
    """Compile `tree` or exit 2 after printing every problem (task spec problems included)."""
    problems = Problems()
    spec, task_file = (None, "")
    if task is not None:
        spec, task_file = load_task(task, problems)
        if spec is None:
            report(problems)
            raise typer.Exit(EXIT_INVALID)
    try:
        return compile_tree(
            tree, task=spec, task_file=task_file, params=parse_params(params), context=context
        )
    except TreeInvalid as err:
        report(err.problems)
        raise typer.Exit(EXIT_INVALID) from None
