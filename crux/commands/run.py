"""`crux run TREE`: validate, then tick to SUCCESS (exit 0), FAILURE (1) or Ctrl-C (130)."""

from __future__ import annotations

import logging
import signal
import sys
from pathlib import Path
from types import FrameType
from typing import Annotated

import typer
from rich.console import Console
from rich.logging import RichHandler
from rich.table import Table

from behaviours.context import RunContext
from crux.commands.loading import ParamOption, TaskOption, load
from crux.runner import Outcome, Runner, RunResult
from crux.task import make_sim_robot


def run(
    tree: Annotated[Path, typer.Argument(help="tree file")],
    task: TaskOption = None,
    param: ParamOption = None,
    rate: Annotated[
        float | None,
        typer.Option(min=0.1, max=10_000.0, help="ticks per second [default: 15]"),
    ] = None,
    max_ticks: Annotated[int | None, typer.Option(min=1, help="give up after N ticks")] = None,
    realtime: Annotated[
        bool, typer.Option("--realtime/--fast", help="pace ticks on the wall clock, or not")
    ] = True,
    seed: Annotated[int, typer.Option(help="seed of the simulated scene (tasks with a scene)")] = 0,
) -> None:
    """Run a tree (in the simulated cell when the task has a `scene`); progress on stdout,
    leaf logs on stderr, stats at the end."""
    out = Console(highlight=False)
    if not out.is_terminal:
        out.width = 160  # piped output: do not squeeze node paths into 80 columns
    err = Console(stderr=True)
    handler: logging.Handler = (
        RichHandler(console=err, show_path=False, markup=False)
        if err.is_terminal
        else logging.StreamHandler(sys.stderr)  # piped: one plain line per record
    )
    logging.basicConfig(level=logging.INFO, format="%(message)s", handlers=[handler], force=True)
    compiled = load(tree, task, param, RunContext())
    if compiled.context.task.get("scene"):
        compiled.context.robot = make_sim_robot(dict(compiled.context.task), seed)
    state = {"tip": ""}

    def progress(runner: Runner) -> None:
        tip = runner.tip() or ""
        if tip != state["tip"]:
            state["tip"] = tip
            t = runner.context.now()
            out.print(f"t={t:7.2f} s  tick {runner.ticks:5d}  {tip}", markup=False)

    runner = Runner(compiled, rate=rate, max_ticks=max_ticks, realtime=realtime, on_tick=progress)

    def on_sigint(_sig: int, _frame: FrameType | None) -> None:
        runner.interrupt()

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        result = runner.run()
    finally:
        signal.signal(signal.SIGINT, previous)
    _summary(out, compiled.name, result)
    sys.stdout.flush()
    raise typer.Exit(result.exit_code)


def _summary(out: Console, name: str, result: RunResult) -> None:
    table = Table(title=f"{name}: per-node statistics (self time, children excluded)")
    for column in ("node", "type", "ticks", "success", "failure", "total ms", "mean µs", "max µs"):
        left = column in ("node", "type")
        table.add_column(column, justify="left" if left else "right", no_wrap=left)
    for s in result.stats:
        table.add_row(
            s.path,
            s.type,
            str(s.ticks),
            str(s.successes),
            str(s.failures),
            f"{s.self_time * 1e3:.3f}",
            f"{s.mean_time * 1e6:.1f}",
            f"{s.max_time * 1e6:.1f}",
        )
    out.print(table)
    for path in result.halted:
        out.print(f"halted: {path}", markup=False)
    line = f"{result.outcome.value.upper()} after {result.ticks} ticks, t={result.time:.2f} s"
    if result.failure is not None and result.outcome != Outcome.SUCCESS:
        line += f": {result.failure.path}: {result.failure.reason}"
    out.print(line, markup=False)
