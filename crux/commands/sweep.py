"""`crux sweep SPEC.yaml [--out DIR] [--workers N] [--ray ADDRESS] [--dry-run]`.

Exit codes: 0 every cell finished; 1 a stage failed (the other cells still ran; rerun to
retry only what is missing); 2 the spec is invalid, the folder is busy, or nothing can render here.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from crux.commands.loading import EXIT_INVALID, report, require_rendering
from crux.problems import TreeInvalid
from crux.sweep.grid import Plan
from crux.sweep.report import UNIT, units
from crux.sweep.run import SweepBusy, SweepResult, prepare, run_sweep
from crux.sweep.runners import JobOutcome, pending
from crux.workers import ClusterError


def _describe(outcome: JobOutcome) -> str:
    job = outcome.job
    if outcome.error:
        return f"{job.kind} {job.key} [{job.label}] FAILED: {outcome.error}"
    record = outcome.record or {}
    m = record.get("metrics", {})
    what = {
        "collect": f"{m.get('episodes')} episodes, success {m.get('success_rate')}",
        "train": f"{m.get('steps')} steps, Q precision {m.get('q_precision')}",
        "eval": f"{m.get('success')}/{m.get('trials')} success",
    }[job.kind]
    return f"{job.kind} [{job.label}]: {what} in {record.get('wall_s')} s"


def _estimate(plan: Plan, timings: Path, workers: int) -> list[str]:
    """Wall-clock estimate of the whole plan from another sweep's seconds per unit."""
    stages = json.loads((timings / "timing.json").read_text())["stages"]
    lines, total = [], 0.0
    for kind, n in units(plan).items():
        per = stages.get(kind, {}).get("s_per_unit")
        if per is None:
            lines.append(f"  {kind}: no timing in {timings}")
            continue
        total += n * per
        lines.append(f"  {kind}: {n} {UNIT[kind]} x {per} s = {n * per / 3600:.2f} h")
    lines.append(f"  total {total:.0f} s on one worker = {total / 3600:.1f} h; "
                 f"~{total / 3600 / workers:.1f} h on {workers} that share no cores")  # fmt: skip
    return lines


def sweep_command(
    spec: Annotated[Path, typer.Argument(help="sweep spec, e.g. sweeps/smoke.yaml")],
    out: Annotated[
        Path | None,
        typer.Option(help="sweep folder (default: runs/sweep-NAME, so a rerun resumes)"),
    ] = None,
    workers: Annotated[int, typer.Option(min=1, max=256, help="jobs in flight")] = 1,
    ray: Annotated[
        str | None, typer.Option(help="Ray cluster address (e.g. 10.0.0.5:6379 or auto)")
    ] = None,
    dry_run: Annotated[bool, typer.Option(help="print the plan, run nothing")] = False,
    estimate_from: Annotated[
        Path | None,
        typer.Option(help="with --dry-run: seconds per unit from this sweep folder's timing.json"),
    ] = None,
) -> None:
    """Run every cell of the spec's grid (collect -> train -> eval), skipping stages whose
    output is complete; writes results.csv, results.md, timing.json and plots/ in the
    sweep folder. Rerunning the same command resumes an interrupted sweep."""
    try:
        plan = prepare(spec, out)
    except TreeInvalid as err:
        report(err.problems)
        raise typer.Exit(EXIT_INVALID) from None
    console = Console(highlight=False)
    todo = pending(plan)
    if dry_run:
        console.print(f"{plan.spec.sweep}: {len(plan.cells)} cells, {len(plan.jobs)} stage "
                      f"jobs ({len(todo)} to run) -> {plan.out}", markup=False)  # fmt: skip
        need = {j.key for j in todo}
        for cell in plan.cells:
            left = [k for k, key in cell.jobs.items() if key in need]
            state = "to run: " + ", ".join(left) if left else "done"
            console.print(f"  {cell.name}: {state}", markup=False)
        console.print("  units: " + ", ".join(f"{n} {UNIT[k]}" for k, n in units(plan).items()))
        if estimate_from is not None:
            for line in _estimate(plan, estimate_from, workers):
                console.print(line, markup=False)
        return
    if not todo:
        console.print(f"nothing to run: every stage is done in {plan.out}", markup=False)
    else:
        require_rendering()
    try:
        with Progress(
            TextColumn("sweep"), BarColumn(), MofNCompleteColumn(),
            TextColumn("{task.fields[line]}"), TimeElapsedColumn(), console=console,
            disable=not todo,
        ) as bar:  # fmt: skip
            task = bar.add_task("sweep", total=len(todo), line="")

            def show(outcome: JobOutcome) -> None:
                bar.update(task, advance=1, line=_describe(outcome)[:70])
                bar.console.print(_describe(outcome), markup=False)

            result: SweepResult = run_sweep(plan, workers, ray, show)
    except (SweepBusy, ClusterError) as err:
        typer.echo(str(err), err=True)
        raise typer.Exit(EXIT_INVALID) from None
    console.print(f"done: {len(plan.cells)} cells -> {result.files['md']}", markup=False)
    if result.failed:
        for outcome in result.failed:
            console.print(_describe(outcome), markup=False)
        raise typer.Exit(1)
