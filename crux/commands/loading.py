"""What `validate`, `run` and `show` share: task and param options, loading with exit 2."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from behaviours.context import RunContext
from crux.compiler import CompiledTree, compile_tree, validate_tree
from crux.problems import Problem, Problems, TreeInvalid, echo, shown
from crux.references import NO_TASK_HINT
from crux.task import load_task, task_of_tree, task_path, tree_task_path
from crux.variants import Variant, load_variant
from crux.yaml_source import parse_value
from sim import gl_backend

EXIT_INVALID = 2

TaskOption = Annotated[
    str | None,
    typer.Option("--task", "-t", help="task spec: a YAML file, or NAME for tasks/NAME/task.yaml"),
]
VariantOption = Annotated[
    str | None,
    typer.Option(
        "--variant",
        "-V",
        help="product variant: NAME for tasks/<task>/variants/NAME.yaml, or a file",
    ),
]
CellOption = Annotated[
    str | None,
    typer.Option(
        "--cell",
        help="cell file (cells/*.yaml, or NAME for cells/NAME.yaml): the robot to command; "
        "without it, the simulated cell",
    ),
]
ParamOption = Annotated[
    list[str] | None,
    typer.Option("--param", "-p", help="tree param as NAME=VALUE (VALUE is YAML); repeatable"),
]


def parse_params(items: list[str] | None) -> dict[str, Any]:
    """`--param NAME=VALUE` values, VALUE read as YAML like a file (`parse_value`); exit 2
    after printing every bad value, located at `--param NAME:LINE:COL`."""
    params: dict[str, Any] = {}
    problems = Problems()
    for item in items or []:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise typer.BadParameter(f"{echo(item)} is not NAME=VALUE", param_hint="--param")
        params[name] = parse_value(name, text, problems) if text else ""
    if problems:
        report(problems)
        raise typer.Exit(EXIT_INVALID)
    return params


def require_rendering() -> None:
    """Before a command that renders: exit 2 when nothing can render here, and say once
    that headless rendering was chosen for the user (sim/gl_backend.py)."""
    why = gl_backend.problem()
    if why is not None:
        typer.echo(why, err=True)
        raise typer.Exit(EXIT_INVALID)
    if (line := gl_backend.note()) is not None:
        typer.echo(line, err=True)


def report(problems: list[Problem]) -> None:
    """Print problems, at most `MAX_SHOWN` per file (`crux.problems.shown`), and the count."""
    for line in shown(problems):
        typer.echo(line, err=True)


def task_named_after(tree: Path) -> str | None:
    """The task `tree` is named after (`crux.task.task_of_tree`), said on stderr so the user
    knows which spec the tree was checked against."""
    task = task_of_tree(tree)
    if task is not None:
        typer.echo(f"task: {task} (named after {tree.name}; --task to choose another)", err=True)
    return task


def no_task_named(tree: Path) -> str:
    """What to do when no task is named after `tree` (`task_named_after` found none)."""
    return f"pass --task TASK (no task is named after {tree.name}: {tree_task_path(tree)})"


def _report_tree(tree: Path, task: str | None, problems: list[Problem], hint: str) -> None:
    """Report `problems`; without a task, the tree's many `${task...}` reads as one line."""
    if task is not None:
        report(problems)
        return
    reads = [p for p in problems if p.hint == NO_TASK_HINT]
    others = [p for p in problems if p.hint != NO_TASK_HINT]
    if others:
        report(others)
    if reads:
        first = reads[0]
        typer.echo(
            f"{tree}: the tree reads the task spec ({len(reads)} reference(s), the first at "
            f"{first.file}:{first.line}:{first.col}) and no task was given: {hint}",
            err=True,
        )


def load_spec(
    task: str | None, variant: str | None, problems: Problems, keep_invalid: bool = False
) -> tuple[dict[str, Any] | None, str, Variant | None]:
    """(task mapping, task file, variant) with the variant's overlay merged in; problems
    are appended (a variant without a task is one). `keep_invalid`: the mapping of a task
    file that parsed despite its problems, to check trees against (`crux.task.load_task`)."""
    if task is None:
        if variant is not None:
            problems.at(variant, None, "--variant needs --task (variants belong to a task)")
        return None, "", None
    chosen = None
    if variant is not None:
        chosen = load_variant(task_path(task), variant, problems)
        if chosen is None:
            return None, "", None
    spec, task_file = load_task(task, problems, variant=chosen, keep_invalid=keep_invalid)
    return spec, task_file, chosen


def load(
    tree: Path,
    task: str | None,
    params: list[str] | None,
    context: RunContext | None = None,
    variant: str | None = None,
    no_task_hint: str = NO_TASK_HINT,
) -> CompiledTree:
    """Compile `tree` or exit 2 after printing every problem (task spec problems included:
    the tree is checked against a task that parsed even when the task has problems). With
    no task, the tree's `${task...}` reads are one line ending in `no_task_hint`."""
    problems = Problems()
    spec, task_file, chosen = load_spec(task, variant, problems, keep_invalid=True)
    if problems:
        if spec is not None or task is None:
            problems.extend(
                validate_tree(
                    tree,
                    task=spec,
                    task_file=task_file,
                    params=parse_params(params),
                    variant=chosen,
                    flow=False,  # what stops the run; `crux validate` adds the dataflow
                )
            )
        _report_tree(tree, task, problems, no_task_hint)
        raise typer.Exit(EXIT_INVALID)
    try:
        return compile_tree(
            tree,
            task=spec,
            task_file=task_file,
            params=parse_params(params),
            context=context,
            variant=chosen,
        )
    except TreeInvalid as err:
        _report_tree(tree, task, err.problems, no_task_hint)
        raise typer.Exit(EXIT_INVALID) from None
