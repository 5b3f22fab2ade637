"""A sweep's results: one row per cell (results.csv, results.md), per-stage timings
(timing.json) and plots made from whichever axes the sweep has.

results.csv holds only what the stages computed (no wall times), so two runs of one spec,
interrupted or not, local or on Ray, can be compared byte for byte; timings are apart.
Plots (matplotlib's object API, no global figure state): success vs p, success vs rollouts
per pose uncertainty (with the 90 % line and the rollouts needed to reach it), sensing bars,
and success per cell for any sweep. Points are the mean over seeds, whiskers the min-max.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections import defaultdict
from collections.abc import Iterable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from crux.evaluation.report import wilson
from crux.sweep.grid import STAGES, Plan
from crux.sweep.runners import JobOutcome

TARGET = 0.9  # the pose-uncertainty ablation: rollouts needed for 90 % success
# The paper's MuJoCo findings (its "Data Collection Ablations"), drawn on the plots for comparison.
PAPER_HIGH_P = (0.6, 0.85)  # high trained-policy success for p in this range
PAPER_ROLLOUTS_90 = {6.0: 400, 12.0: 700}  # pose uncertainty mm -> rollouts for 90 %
UNIT = {"collect": "episodes", "train": "steps", "eval": "trials"}


def rows(plan: Plan, outcomes: dict[str, JobOutcome]) -> list[dict[str, Any]]:
    """One row per cell: its axis values, then each stage's metrics (blank if not run)."""
    out = []
    for cell in plan.cells:
        row: dict[str, Any] = {"cell": cell.name, **cell.values}
        status = "ok"
        for kind in STAGES:
            outcome = outcomes.get(cell.jobs[kind])
            metrics = outcome.record["metrics"] if outcome and outcome.record else {}
            if outcome is None:
                status = "not run" if status == "ok" else status
            elif outcome.error and status == "ok":
                status = f"{kind} failed: {outcome.error}"
            pick = {
                "collect": ("episodes", "success_rate", "datapoints"),
                "train": ("steps", "q_precision", "q_recall"),
                "eval": (
                    "trials",
                    "success_rate",
                    "partial_rate",
                    "silent_failure_rate",
                    "max_force_n_median",
                ),
            }[kind]
            for name in pick:
                row[f"{kind}_{name}"] = metrics.get(name)
            if kind == "eval":
                lo, hi = metrics.get("success_ci95") or (None, None)
                row["eval_ci95_low"], row["eval_ci95_high"] = lo, hi
        row["status"] = status
        out.append(row)
    return out


def _csv(table: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(table[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(table)
    return buf.getvalue()


def _md(table: list[dict[str, Any]]) -> str:
    if not table:
        return ""
    head = list(table[0])
    cell = lambda v: "-" if v is None else f"{v:.3g}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(cell(r[k]) for k in head) + " |" for r in table]
    return "\n".join(lines) + "\n"


def groups(plan: Plan, table: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows merged over the seed axis: mean, min and max eval success, number of seeds, and
    the 95 % interval of all their trials pooled (the spread one seed can show)."""
    axes = [a for a in plan.spec.grid.axes() if a != "seed"]
    merged: dict[tuple[Any, ...], list[tuple[float, int]]] = defaultdict(list)
    for row in table:
        merged.setdefault(tuple(row[a] for a in axes), [])
        if row["eval_success_rate"] is not None:
            rate, trials = float(row["eval_success_rate"]), int(row["eval_trials"])
            merged[tuple(row[a] for a in axes)].append((rate, trials))
    out = []
    for values, runs in merged.items():
        rates = [r for r, _ in runs]
        mean = round(sum(rates) / len(rates), 4) if rates else None
        n = sum(t for _, t in runs)
        lo, hi = wilson(round(sum(r * t for r, t in runs)), n) if n else (None, None)
        out.append({**dict(zip(axes, values, strict=True)), "seeds": len(rates),
                    "success_mean": mean, "success_min": min(rates, default=None),
                    "success_max": max(rates, default=None), "trials": n,
                    "ci95_low": lo if lo is None else round(lo, 4),
                    "ci95_high": hi if hi is None else round(hi, 4)})  # fmt: skip
    return out


def _spread(merged: list[dict[str, Any]]) -> tuple[str, str]:
    """Which error bars the plots draw, as (low key, high key): min-max over seeds, or with
    one seed per point the trials' 95 % interval."""
    if all(g["seeds"] <= 1 for g in merged):
        return "ci95_low", "ci95_high"
    return "success_min", "success_max"


def _bar_label(merged: list[dict[str, Any]]) -> str:
    several = _spread(merged)[0] == "success_min"
    return "mean over seeds, bars min-max" if several else "one seed, bars: 95 % CI of the trials"


def rollouts_needed(plan: Plan, merged: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per combination of the other axes: the fewest episodes whose mean success >= 90 %."""
    if "episodes" not in plan.spec.grid.axes():
        return []
    others = [a for a in plan.spec.grid.axes() if a not in ("seed", "episodes")]
    best: dict[tuple[Any, ...], int | None] = {}
    for g in sorted(merged, key=lambda g: g["episodes"]):
        key = tuple(g[a] for a in others)
        best.setdefault(key, None)
        ok = g["success_mean"] is not None and g["success_mean"] >= TARGET
        if best[key] is None and ok:
            best[key] = g["episodes"]
    return [{**dict(zip(others, k, strict=True)), "episodes_for_90": v} for k, v in best.items()]


def _series(merged: list[dict[str, Any]], x: str, axes: Iterable[str]) -> dict[str, list]:
    """Lines of (x, mean, low, high), one per combination of the other axes (`_spread`)."""
    others = [a for a in axes if a not in ("seed", x)]
    lines: dict[str, list] = defaultdict(list)
    low, high = _spread(merged)
    for g in sorted(merged, key=lambda g: g[x]):
        if g["success_mean"] is None:
            continue
        name = " ".join(f"{a}={g[a]}" for a in others) or "all"
        lines[name].append((g[x], g["success_mean"], g[low], g[high]))
    return lines


def _line_plot(merged: list[dict[str, Any]], x: str, axes: list[str], path: Path,
               xlabel: str, target: bool = False) -> None:  # fmt: skip
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    for name, points in _series(merged, x, axes).items():
        xs, mean, lo, hi = zip(*points, strict=True)
        err = [[m - a for m, a in zip(mean, lo, strict=True)],
               [b - m for m, b in zip(mean, hi, strict=True)]]  # fmt: skip
        ax.errorbar(xs, mean, yerr=err, marker="o", capsize=3, label=name)
    if target:
        ax.axhline(TARGET, color="k", ls="--", lw=0.8, label="90 %")
        for mm, n in PAPER_ROLLOUTS_90.items():
            ax.axvline(n, color="grey", ls=":", lw=1)
            ax.annotate(f"paper {mm:g} mm", (n, 0.02), rotation=90, fontsize=7, color="grey")
    if x == "p":
        ax.axvspan(*PAPER_HIGH_P, color="tab:green", alpha=0.1, label="paper: high success")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"eval success rate ({_bar_label(merged)})", fontsize=8)
    ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def _bars(merged: list[dict[str, Any]], labels: list[str], path: Path, title: str) -> None:
    fig = Figure(figsize=(max(4.0, 0.9 * len(labels) + 2), 4))
    ax = fig.subplots()
    means = [g["success_mean"] or 0.0 for g in merged]
    low, high = _spread(merged)
    lo = [m - (g[low] if g[low] is not None else m) for m, g in zip(means, merged, strict=True)]
    hi = [(g[high] if g[high] is not None else m) - m for m, g in zip(means, merged, strict=True)]
    ax.bar(range(len(labels)), means, yerr=[lo, hi], capsize=4, color="tab:blue")
    ax.set_xticks(range(len(labels)), labels, rotation=30 if len(labels) > 4 else 0,
                  fontsize=8)  # fmt: skip
    ax.set_ylabel(f"eval success rate ({_bar_label(merged)})", fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def plots(plan: Plan, merged: list[dict[str, Any]], folder: Path) -> list[Path]:
    """The plots this sweep's axes allow; returns their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    axes = list(plan.spec.grid.axes())
    grid = plan.spec.grid.axes()
    made = []
    if len(grid.get("p", [])) > 1:
        made.append(folder / "success_vs_p.png")
        _line_plot(merged, "p", axes, made[-1], "p (random-action probability in collection)")
    if len(grid.get("episodes", [])) > 1:
        made.append(folder / "success_vs_rollouts.png")
        _line_plot(merged, "episodes", axes, made[-1], "collected rollouts", target=True)
    if len(grid.get("sensing", [])) > 1:
        made.append(folder / "sensing.png")
        others = [a for a in axes if a not in ("seed", "sensing")]
        labels = [" ".join(str(g[a]) for a in ["sensing", *others]) for g in merged]
        _bars(merged, labels, made[-1], "sensing")
    made.append(folder / "success_by_cell.png")
    labels = [" ".join(f"{a}={g[a]}" for a in axes if a != "seed") or "all" for g in merged]
    _bars(merged, labels, made[-1], f"{plan.spec.sweep}: success per cell")
    return made


def _ran(outcome: JobOutcome) -> int:
    """Units the job's recorded wall time paid for (a resumed collection: only its new ones)."""
    assert outcome.record is not None
    if outcome.job.kind == "collect":
        return int(outcome.record["metrics"]["episodes_this_run"])
    return outcome.job.units


def timing(plan: Plan, outcomes: dict[str, JobOutcome]) -> dict[str, Any]:
    """Per stage kind: jobs, wall seconds and seconds per unit (episode, step, trial) of
    the jobs that ran (the estimate of a bigger sweep scales these)."""
    out: dict[str, Any] = {}
    for kind in STAGES:
        done = [o for o in outcomes.values() if o.job.kind == kind and o.record]
        wall = sum(o.record["wall_s"] for o in done if o.record)
        units = sum(_ran(o) for o in done)
        per = round(wall / units, 4) if units else None
        out[kind] = {"jobs": len(done), "wall_s": round(wall, 2), "unit": UNIT[kind],
                     "units": units, "s_per_unit": per}  # fmt: skip
    return out


def units(plan: Plan) -> dict[str, int]:
    """Episodes, training steps and trials the whole plan needs (distinct jobs)."""
    total: dict[str, int] = dict.fromkeys(STAGES, 0)
    for job in plan.jobs.values():
        total[job.kind] += job.units
    return total


def _write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _invocations(out: Path, outcomes: dict[str, JobOutcome], wall_s: float) -> list[dict]:
    """Every invocation that ran something, this one appended: a resumed sweep's wall-clock
    is their sum."""
    try:
        earlier = json.loads((out / "timing.json").read_text()).get("invocations", [])
    except (OSError, json.JSONDecodeError):
        earlier = []
    ran = sum(1 for o in outcomes.values() if o.record is None or not o.record.get("skipped"))
    if ran:
        stamp = datetime.now(UTC).isoformat(timespec="seconds")
        earlier.append({"finished": stamp, "wall_s": round(wall_s, 2), "jobs_run": ran})
    return earlier


def write(plan: Plan, outcomes: dict[str, JobOutcome], wall_s: float) -> dict[str, Path]:
    """results.csv, results.md, timing.json and plots/ in the sweep folder."""
    out = plan.out
    table = rows(plan, outcomes)
    merged = groups(plan, table)
    needed = rollouts_needed(plan, merged)
    made = plots(plan, merged, out / "plots")
    times: dict[str, Any] = {
        "stages": timing(plan, outcomes),
        "invocations": _invocations(out, outcomes, wall_s),
    }
    times["sweep_wall_s"] = round(sum(i["wall_s"] for i in times["invocations"]), 2)
    _write(out / "results.csv", _csv(table))
    _write(out / "timing.json", json.dumps(times, indent=1) + "\n")
    doc = [f"# Sweep {plan.spec.sweep}", "", plan.spec.description, "",
           f"{len(plan.cells)} cells, {len(plan.jobs)} stage jobs.", "",
           "## Cells", "", _md(table), "## Over seeds", "", _md(merged)]  # fmt: skip
    if needed:
        doc += ["## Rollouts needed for 90 % success", "", _md(needed)]
    doc += ["## Plots", ""] + [f"![{p.stem}](plots/{p.name})" for p in made]
    runs = times["invocations"]
    doc += ["", "## Timing (each stage as recorded when it ran)", "",
            f"Sweep wall-clock: {times['sweep_wall_s']} s over {len(runs)} invocation(s) "
            "that ran stages.", "", _md(
        [{"stage": k, **v} for k, v in times["stages"].items()])]  # fmt: skip
    _write(out / "results.md", "\n".join(doc) + "\n")
    return {"csv": out / "results.csv", "md": out / "results.md", "timing": out / "timing.json"}
