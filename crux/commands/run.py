"""`crux run TREE [--cell FILE]`: validate, then tick to SUCCESS (exit 0), FAILURE (1) or
Ctrl-C (130); exit 2 when the tree, task or cell file is invalid or the cell's arm does not
answer."""

from __future__ import annotations

import logging
import signal
import sys
import time
from pathlib import Path
from types import FrameType
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.logging import RichHandler
from rich.table import Table

from behaviours.context import RunContext
from crux.cell_file import STANDIN
from crux.cell_robot import CellRobot
from crux.commands.loading import (
    EXIT_INVALID,
    CellOption,
    ParamOption,
    TaskOption,
    VariantOption,
    load,
    require_rendering,
)
from crux.debugger import Debugger
from crux.evaluation.campaign import new_run_dir
from crux.runner import Runner, RunResult, RunStatus
from crux.sim_cell import make_sim_robot
from crux.trace import TraceWriter
from crux.viewer.server import ViewerServer

RUNS = Path("runs")
LIVE_GRACE_S = 2.0  # --live: serve this long after the run so open pages fetch the last ticks


def run(
    tree: Annotated[Path, typer.Argument(help="tree file")],
    task: TaskOption = None,
    variant: VariantOption = None,
    cell: CellOption = None,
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
    runs: Annotated[Path, typer.Option(help="trace into RUNS/<time>-<tree>/trace.sqlite")] = RUNS,
    live: Annotated[bool, typer.Option(help="serve the trace viewer while the tree runs")] = False,
    breaks: Annotated[
        list[str] | None,
        typer.Option("--break", help="--live: pause before this node ticks (repeatable)"),
    ] = None,
) -> None:
    """Run a tree (in the simulated cell when the task has a `scene`, on the cell file's robot
    with --cell); progress on stdout, leaf logs on stderr, stats at the end."""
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
    compiled = load(tree, task, param, RunContext(), variant)
    backend = _cell_robot(compiled.context, cell, seed) if cell is not None else None
    if backend is None and compiled.context.task.get("scene"):
        require_rendering()
        compiled.context.robot = make_sim_robot(dict(compiled.context.task), seed)
    state = {"tip": ""}

    def progress(runner: Runner) -> None:
        tip = runner.tip() or ""
        if tip != state["tip"]:
            state["tip"] = tip
            t = runner.context.now()
            out.print(f"t={t:7.2f} s  tick {runner.ticks:5d}  {tip}", markup=False)

    runner = Runner(compiled, rate=rate, max_ticks=max_ticks, realtime=realtime)
    scene_seed = seed if compiled.context.robot is not None else None
    if breaks and not live:
        raise typer.BadParameter(
            "breakpoints are set and stepped in the --live page", param_hint="--break"
        )
    try:
        debugger = Debugger(runner, breaks or []) if live else None
    except ValueError as e:
        raise typer.BadParameter(str(e), param_hint="--break") from None
    tracer, viewer = _trace(out, runner, tree, task, scene_seed, runs, live)
    if debugger is not None and viewer is not None:
        debugger.on_pause = tracer.flush
        viewer.debugger = debugger

    def on_tick(r: Runner) -> None:
        tracer.record(r)
        progress(r)

    runner.on_tick = on_tick

    def on_sigint(_sig: int, _frame: FrameType | None) -> None:
        runner.interrupt()

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        result = runner.run()
    finally:
        signal.signal(signal.SIGINT, previous)
        tracer.close()
        if backend is not None:
            _loop_line(out, backend.backend.loop_report())
            backend.close()
        if viewer is not None:
            time.sleep(LIVE_GRACE_S)
            viewer.shutdown()
            viewer.server_close()
    _summary(out, compiled.name, result)
    out.print(f"trace: {tracer.path} (crux view {tracer.path.parent})", markup=False)
    sys.stdout.flush()
    raise typer.Exit(result.exit_code)


def _cell_robot(context: RunContext, spec: str, seed: int) -> CellRobot:
    """The cell file's robot under the task's envelope, set as the run's robot; exit 2 when
    the cell is invalid or its arm does not answer (`crux robot check` says which device)."""
    from crux.cell_robot import cell_robot
    from crux.commands.robot import cell_or_exit
    from fr3.connection import DeviceUnavailable

    cell = cell_or_exit(spec)
    if cell.backend == STANDIN:
        require_rendering()
    try:
        made = cell_robot(dict(context.task), seed, cell)
    except DeviceUnavailable as err:
        typer.echo(f"{spec}: {err} (crux robot check --cell {spec} reads each device)", err=True)
        raise typer.Exit(EXIT_INVALID) from None
    context.robot = made.robot
    return made


def _loop_line(out: Console, loop: dict[str, Any]) -> None:
    from crux.evaluation.report import loop_line  # matplotlib: only for a cell's run

    out.print(loop_line(loop), markup=False)


def _trace(
    out: Console,
    runner: Runner,
    tree: Path,
    task: str | None,
    seed: int | None,
    runs: Path,
    live: bool,
) -> tuple[TraceWriter, ViewerServer | None]:
    """The run's trace writer and, with `--live`, the viewer serving it (URL on stdout)."""
    meta = {"tree": str(tree), "task": task or "", "variant": runner.tree.variant}
    path = new_run_dir(str(tree), runs) / "trace.sqlite"
    tracer = TraceWriter(path, runner, seed=seed, meta=meta)
    if not live:
        return tracer, None
    viewer = ViewerServer(tracer.path, live=True)
    viewer.start()
    out.print(f"live viewer: {viewer.url}", markup=False)
    sys.stdout.flush()
    return tracer, viewer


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
    if result.failure is not None and result.outcome != RunStatus.SUCCESS:
        line += f": {result.failure.path}: {result.failure.reason}"
    out.print(line, markup=False)
