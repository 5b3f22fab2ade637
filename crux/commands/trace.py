"""`crux trace summary RUN`: per-node RUNNING time and outcome counts, and every failure;
`crux trace diff RUN_A RUN_B`: two evaluations' failures per node and the flipped trials;
`crux trace export RUN --format btlog -o FILE`: one trial for Groot2's replay."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from crux.viewer.campaign import NotARun, NotComparable, campaign, compare
from crux.viewer.server import resolve_trace
from crux.viewer.summary import TrialSummary, connect, summarise, trials

app = typer.Typer(no_args_is_help=True, help="Read a run's trace (runs/<id>/trace.sqlite).")


@app.command()
def summary(
    run: Annotated[Path, typer.Argument(help="run folder (runs/<id>/) or its trace.sqlite")],
    trial: Annotated[int | None, typer.Option(help="one trial only [default: all]")] = None,
) -> None:
    """Per node: time RUNNING, successes, failures; then each failure's node, reason, tick."""
    trace = _trace(run)
    out = Console(highlight=False)
    if not out.is_terminal:
        out.width = 160  # piped: keep node paths on one line
    db = connect(trace)
    try:
        chosen = trials(db) if trial is None else [trial]
        if trial is not None and trial not in trials(db):
            typer.echo(f"{trace}: no trial {trial} (trials: {trials(db)})", err=True)
            raise typer.Exit(2)
        for t in chosen:
            _print(out, summarise(db, t))
    finally:
        db.close()


def _trace(run: Path) -> Path:
    """RUN's trace file; exit 2 saying so when there is none or RUN is some other file
    (sqlite would fail later with a traceback: "file is not a database")."""
    trace = resolve_trace(run)
    if not trace.is_file():
        typer.echo(f"{run}: no trace.sqlite there", err=True)
        raise typer.Exit(2)
    with trace.open("rb") as f:
        if f.read(16) != b"SQLite format 3\x00":
            typer.echo(f"{trace}: not a trace (no SQLite file): give runs/<id>/", err=True)
            raise typer.Exit(2)
    return trace


def _print(out: Console, s: TrialSummary) -> None:
    title = f"trial {s.trial}: {s.outcome} after {s.ticks} ticks, t={s.end_time:.2f} s"
    table = Table(title=title)
    for column in ("node", "type", "running s", "success", "failure"):
        left = column in ("node", "type")
        table.add_column(column, justify="left" if left else "right", no_wrap=left)
    for n in s.nodes:
        table.add_row(n.path, n.type, f"{n.running_time:.3f}", str(n.successes), str(n.failures))
    out.print(table)
    out.print(f"{len(s.failures)} failure(s)", markup=False)
    for f in s.failures:
        out.print(f"  tick {f.tick} (t={f.tree_time:.2f} s): {f.path}: {f.reason}", markup=False)


@app.command()
def diff(
    run_a: Annotated[Path, typer.Argument(help="evaluation run folder (the before)")],
    run_b: Annotated[Path, typer.Argument(help="evaluation run folder (the after)")],
) -> None:
    """Failures per node in both evaluations, then the common seeds whose result or tree
    outcome flipped. Exit 2 when a folder is no evaluation or the two share no seed."""
    try:
        d = compare(campaign(run_a), campaign(run_b))
    except (NotARun, NotComparable) as e:
        typer.echo(str(e), err=True)
        raise typer.Exit(2) from None
    out = Console(highlight=False)
    if not out.is_terminal:
        out.width = 160
    for side, run in (("a", run_a), ("b", run_b)):
        tree, n = d[side]["tree"], d["trials"][side]
        out.print(f"{side.upper()}: {run} ({tree}, {n} trial(s))", markup=False)
    n, ok = d["common_seeds"], d["success"]
    out.print(f"{n} common seed(s): success A {ok['a']}/{n}, B {ok['b']}/{n}", markup=False)
    table = Table(title="trials failed at each node (all trials of each run)")
    for column in ("node", "A", "B", "change"):
        table.add_column(column, justify="left" if column == "node" else "right", no_wrap=True)
    for node in d["nodes"]:
        table.add_row(node["path"], str(node["a"]), str(node["b"]), f"{node['b'] - node['a']:+d}")
    out.print(table)
    out.print(f"{len(d['flipped'])} trial(s) flipped", markup=False)
    for f in d["flipped"]:
        a, b = f["a"], f["b"]
        out.print(
            f"  seed {f['seed']}: {_said(a)} -> {_said(b)} (trial {a['index']} / {b['index']})",
            markup=False,
        )


def _said(t: dict) -> str:
    """A trial's result, tree outcome and failing node in one phrase."""
    where = f" at {t['failed_node']}" if t["failed_node"] and t["result"] != "success" else ""
    return f"{t['result']} ({t['outcome']}{where})"


@app.command("export")
def export_trace(
    run: Annotated[Path, typer.Argument(help="run folder (runs/<id>/) or its trace.sqlite")],
    output: Annotated[Path, typer.Option("--output", "-o", help="the .btlog to write")],
    fmt: Annotated[str, typer.Option("--format", help="btlog: Groot2's replay")] = "btlog",
    trial: Annotated[int, typer.Option(help="the trial to export")] = 0,
) -> None:
    """One trial as BehaviorTree.CPP's FileLogger2 file, which Groot2 replays
    (crux/btcpp/btlog.py)."""
    from behaviours.registry import load_registry
    from crux.btcpp.btlog import NoTrial, write_btlog

    if fmt != "btlog":
        raise typer.BadParameter(f"{fmt!r}: the one format is btlog", param_hint="--format")
    if output.suffix != ".btlog":
        raise typer.BadParameter("Groot2 opens only files named *.btlog", param_hint="--output")
    trace = _trace(run)
    output.parent.mkdir(parents=True, exist_ok=True)
    try:
        n = write_btlog(trace, trial, output, load_registry())
    except NoTrial as err:
        typer.echo(f"{trace}: {err}", err=True)
        raise typer.Exit(2) from None
    typer.echo(f"wrote {output} ({n} transitions)", err=True)
