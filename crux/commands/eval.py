"""`crux eval TREE --task T --trials N --seed S`: seeded trials in sim, judged by ground truth.

Every trial runs under the task's safety envelope (`safety:`); faults are injected as the
task's `faults:` section says, or as `--faults SPEC.yaml` says instead (docs/safety.md).

Exit codes: 0 all trials ran (whatever their outcome), the success rate is at least
`--fail-under` and the silent-failure rate (tree SUCCESS that ground truth denies) at most
`--max-silent`; 1 a trial raised an error, the rate is below `--fail-under` or the silent rate
above `--max-silent` (the whole run folder is written first); 2 the tree,
task or an option is invalid, `--resume` finds trials of other settings, or nothing can render
here (no display, no EGL; nothing ran). Without a display it renders with EGL by itself.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from crux.cell_file import STANDIN, cell_path, load_cell
from crux.commands.loading import (
    EXIT_INVALID,
    CellOption,
    ParamOption,
    VariantOption,
    load_spec,
    parse_params,
    report,
    require_rendering,
)
from crux.compiler import compile_tree
from crux.problems import Problems, TreeInvalid
from crux.trace import FRAMES_EVERY
from crux.workers import ClusterError


def parse_noise(text: str | None, distribution: str, axes: str = "all") -> dict[str, Any] | None:
    """`MM,DEG` -> the oracle noise model the trials run under (None: as the task says)."""
    if text is None:
        return None
    parts = text.split(",")
    try:
        mm, deg = (float(p) for p in parts)
    except ValueError:
        raise typer.BadParameter(
            f"'{text}' is not MM,DEG (e.g. 2,2)", param_hint="--noise"
        ) from None
    if mm < 0 or deg < 0:
        raise typer.BadParameter("noise must be >= 0", param_hint="--noise")
    return {"distribution": distribution, "trans_mm": mm, "rot_deg": deg, "axes": axes}


def parse_trace_frames(text: str | None, trace: bool) -> int:
    """`--trace-frames N|off` -> ticks between the trace's wrist frames (0: none)."""
    if text is None:
        return FRAMES_EVERY
    if not trace:
        raise typer.BadParameter(
            "frames are part of the trace: add --trace", param_hint="--trace-frames"
        )
    if text.strip().lower() == "off":
        return 0
    try:
        every = int(text)
    except ValueError:
        every = 0
    if every < 1:
        raise typer.BadParameter(
            f"'{text}' is not a tick count >= 1 or 'off' (e.g. 15, or off for no frames)",
            param_hint="--trace-frames",
        )
    return every


def eval_command(
    tree: Annotated[Path, typer.Argument(help="tree file")],
    task: Annotated[str, typer.Option("--task", "-t", help="task spec: a file or NAME")],
    variant: VariantOption = None,
    cell: CellOption = None,
    trials: Annotated[int, typer.Option(min=1, help="number of trials")] = 10,
    seed: Annotated[int, typer.Option(min=0, help="seed of trial 0; trial i uses seed + i")] = 0,
    noise: Annotated[
        str | None,
        typer.Option(help="MM,DEG: perceive through the oracle with this pose noise"),
    ] = None,
    noise_dist: Annotated[
        str, typer.Option(help="oracle noise distribution: gaussian or uniform")
    ] = "gaussian",
    noise_axes: Annotated[
        str, typer.Option(help="oracle noise axes: all, or planar (x, y and yaw only)")
    ] = "all",
    workers: Annotated[int, typer.Option(min=1, max=64, help="worker processes")] = 1,
    ray: Annotated[
        str | None,
        typer.Option(help="HOST:PORT of a Ray cluster: trials run there (docs/results.md)"),
    ] = None,
    max_ticks: Annotated[int, typer.Option(min=1, help="tick budget per trial")] = 1800,
    param: ParamOption = None,
    out: Annotated[
        Path | None, typer.Option(help="run folder [default: runs/<time>-<tree>]")
    ] = None,
    video: Annotated[bool, typer.Option(help="record overview+wrist video per trial")] = False,
    trace: Annotated[bool, typer.Option(help="record the trace (trace.sqlite)")] = False,
    trace_frames: Annotated[
        str | None,
        typer.Option(
            metavar="N|off",
            show_default=str(FRAMES_EVERY),
            help="--trace: a wrist frame every N ticks, or off (the cheapest trace)",
        ),
    ] = None,
    faults: Annotated[
        Path | None,
        typer.Option(help="fault spec (YAML, `faults:` list): replaces the task's faults"),
    ] = None,
    resume: Annotated[
        bool,
        typer.Option(help="keep the trials already in --out, run the rest (or more: --trials)"),
    ] = False,
    fail_under: Annotated[
        float, typer.Option(min=0.0, max=100.0, help="exit 1 below this success %")
    ] = 0.0,
    max_silent: Annotated[
        float | None,
        typer.Option(
            help="exit 1 when the silent-failure rate (tree SUCCESS, ground truth denies; a "
            "fraction 0..1) exceeds this",
        ),
    ] = None,
) -> None:
    """Evaluate TREE on TASK: per trial success, partial success, peak force, cycle time and
    the node that failed; writes report.md, results.json and plots to the run folder."""
    from crux.evaluation.campaign import Evaluation, ResumeError, evaluate, new_run_dir
    from crux.evaluation.trial import TrialSpec
    from crux.yaml_source import deep_merge

    require_rendering()
    if resume and out is None:
        raise typer.BadParameter("name the run folder to resume with --out", param_hint="--resume")
    if noise_dist not in ("gaussian", "uniform"):
        raise typer.BadParameter("gaussian or uniform", param_hint="--noise-dist")
    if noise_axes not in ("all", "planar"):
        raise typer.BadParameter("all or planar", param_hint="--noise-axes")
    if max_silent is not None and not 0.0 <= max_silent <= 1.0:  # NaN too
        raise typer.BadParameter(
            f"{max_silent:g} is not a fraction 0..1 (0.01 allows 1 % of trials)",
            param_hint="--max-silent",
        )
    frames_every = parse_trace_frames(trace_frames, trace)
    noise_model = parse_noise(noise, noise_dist, noise_axes)
    params = parse_params(param)
    overrides: dict[str, Any] = (
        {"perception": {"adapter": "oracle", "noise": noise_model}} if noise_model else {}
    )
    problems = Problems()
    if faults is not None:
        from crux.evaluation.fault_models import load_faults

        fault_list = load_faults(faults, problems)
        if fault_list is None:
            report(problems)
            raise typer.Exit(EXIT_INVALID)
        overrides["faults"] = fault_list
    spec, task_file, chosen = load_spec(task, variant, problems)
    cell_file = str(cell_path(cell)) if cell is not None else None
    found = load_cell(cell_file, problems) if cell_file is not None else None
    if found is not None and found.backend != STANDIN:
        typer.echo(
            f"{cell_file}: backend {found.backend} commands a robot; an evaluation judges "
            "each trial by the simulated scene's ground truth, which a robot has not: on the "
            f"robot, crux run --cell {cell_file} (you judge the run) or crux collect --cell "
            f"{cell_file} (the tree labels each episode); to evaluate the backend's code, a "
            "fr3_standin cell (cells/fr3_standin.yaml)",
            err=True,
        )
        raise typer.Exit(EXIT_INVALID)
    if spec is None or problems:
        report(problems)
        raise typer.Exit(EXIT_INVALID)
    try:  # validate once here, before any worker starts
        compile_tree(
            tree,
            task=deep_merge(spec, overrides),
            task_file=task_file,
            params=params,
            variant=chosen,
        )
    except TreeInvalid as err:
        report(err.problems)
        raise typer.Exit(EXIT_INVALID) from None
    base = TrialSpec(
        tree=str(tree),
        task=task,
        seed=seed,
        params=params,
        overrides=overrides,
        variant=variant,
        max_ticks=max_ticks,
        video=video,
        trace=trace,
        trace_frames=frames_every,
        cell=cell_file,
    )
    command = shlex.join(["crux", *sys.argv[1:]])
    as_run = deep_merge(spec, overrides)
    ev = Evaluation(
        base,
        trials,
        workers,
        as_run.get("perception"),
        command,
        faults=list(as_run.get("faults") or []),
        safety=as_run.get("safety"),
        extra={"cell": cell_file} if cell_file is not None else {},
    )
    run_dir = out if out is not None else new_run_dir(str(tree))
    console = Console(stderr=True)
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("ok {task.fields[ok]}  partial {task.fields[partial]}"),
        TimeElapsedColumn(),
        console=console,
    ) as progress:
        bar = progress.add_task(f"{tree.stem}", total=trials, ok=0, partial=0)
        counts = {"ok": 0, "partial": 0}

        def done(row: dict[str, Any]) -> None:
            counts["ok"] += row["success"]
            counts["partial"] += row["partial"]
            progress.update(bar, advance=1, ok=counts["ok"], partial=counts["partial"])

        try:
            doc = evaluate(ev, run_dir, done, resume=resume, ray_address=ray)
        except (ResumeError, ClusterError) as err:
            progress.stop()
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(EXIT_INVALID) from None
    s = doc["summary"]
    typer.echo(
        f"{s['success']}/{s['trials']} success, {s['partial']} partial, "
        f"{s['silent_failure']} silent, {s['errors']} error(s) -> {run_dir}/report.md"
    )
    rate = 100.0 * (s["success_rate"] or 0.0)
    # the count, not the summary's rate rounded to 4 places (1 of 199 read 0.005, not above it)
    silent = s["silent_failure"] / s["trials"] if s["trials"] else 0.0
    too_silent = max_silent is not None and silent > max_silent
    if too_silent:
        typer.echo(
            f"silent failures: {s['silent_failure']}/{s['trials']} = {silent:.4g} exceeds "
            f"--max-silent {max_silent:g} (tree SUCCESS that ground truth denies)",
            err=True,
        )
    if s["errors"] or rate < fail_under or too_silent:
        raise typer.Exit(1)
