"""The human side of an evaluation: summary numbers, plots (matplotlib) and `report.md`.

Rates carry a 95 % Wilson score interval: at 100 trials a rate is known to about +-10
points, which is what a reader needs to compare two rows of a table.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections import Counter
from pathlib import Path
from typing import Any

import matplotlib

from crux.evaluation.audit import fault_counts

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

Z95 = 1.959964
REPORT_TRIALS = 200  # report.md lists at most this many trials; trials.csv has every one


def wilson(k: int, n: int) -> tuple[float, float]:
    """95 % Wilson score interval of a rate k/n (0..1)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    centre = (p + Z95**2 / (2 * n)) / (1 + Z95**2 / n)
    half = Z95 * math.sqrt(p * (1 - p) / n + Z95**2 / (4 * n * n)) / (1 + Z95**2 / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


# A measured number, or a range the reason gives ("9.4 to 17.0"); not the digits inside a
# name (pick2).
_NUMBER = re.compile(r"(?<![\w.])(-?\d+(?:\.\d+)?)(?: to (-?\d+(?:\.\d+)?))?")
_SLOT = "\0"  # where a number stood (no reason holds a NUL)


def grouped_causes(causes: dict[str, int]) -> list[tuple[int, str]]:
    """(count, text) per node and cause, most frequent first. Causes of one node that differ
    only in their numbers (what was measured: "drifting 4.92 N/s", "still 24.9 mm above the
    goal", or a parameter) are one line with each number's range over them, so 100 trials
    failing one check read as one line, not one per measured value; another node stays apart."""
    groups: dict[tuple[str, str], list[tuple[list[tuple[str, str]], int]]] = {}
    for cause, n in causes.items():
        head, colon, reason = cause.partition(": ")
        node, text = (head + colon, reason) if colon else ("", cause)
        key = (node, _NUMBER.sub(_SLOT, text))
        spans = [(m[1], m[2] or m[1]) for m in _NUMBER.finditer(text)]
        groups.setdefault(key, []).append((spans, n))
    out = []
    for (node, pattern), members in groups.items():
        ranges = []
        for slot in zip(*(spans for spans, _ in members), strict=True):
            lo, hi = min((a for a, _ in slot), key=float), max((b for _, b in slot), key=float)
            ranges.append(lo if float(lo) == float(hi) else f"{lo} to {hi}")
        pieces = pattern.split(_SLOT)
        text = "".join(p + v for p, v in zip(pieces, [*ranges, ""], strict=True))
        out.append((sum(n for _, n in members), node + text))
    return sorted(out, key=lambda item: -item[0])


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"mean": None, "median": None, "max": None}
    a = np.asarray(values, dtype=float)
    return {
        "mean": round(float(a.mean()), 4),
        "median": round(float(np.median(a)), 4),
        "max": round(float(a.max()), 4),
    }


def failure_cause(row: dict[str, Any]) -> str | None:
    """Why a trial did not succeed: the tree's failing node and reason, or, when the tree
    reported SUCCESS, what ground truth says instead; None for a real success."""
    if row["success"]:
        return None
    if row["outcome"] == "success":
        state = "partial (on the goal, not seated)" if row["partial"] else "not on the goal"
        return f"tree SUCCESS but ground truth: {state}"
    if row["outcome"] == "safety_stop" and row.get("safety_stop"):
        return f"safety stop: {row['safety_stop']['limit']}"
    if row["failed_node"]:
        return f"{row['failed_node']}: {row['failure_reason']}"
    return row["failure_reason"] or row["outcome"]


def silent_failure(row: dict[str, Any]) -> bool:
    """The tree reported SUCCESS and ground truth denies it: the miss a deployment would ship
    (a partial, on the goal but not seated, is one too)."""
    return row["outcome"] == "success" and not row["success"]


def summarise(rows: list[dict[str, Any]], faults: list[str] | None = None) -> dict[str, Any]:
    """Success and partial-success rates (with intervals), silent failures (with interval),
    force, time, failure causes, safety stops per limit, unsafe trials, and per fault type
    (`faults`: the configured types) the injected / recovered / aborted safely / unsafe
    counts."""
    n = len(rows)
    ok = sum(r["success"] for r in rows)
    silent = sum(silent_failure(r) for r in rows)
    part = sum(r["partial"] for r in rows)
    either = sum(r["success"] or r["partial"] for r in rows)
    causes = Counter(cause for r in rows if (cause := failure_cause(r)))
    return {
        "trials": n,
        "success": ok,
        "partial": part,
        "success_rate": round(ok / n, 4) if n else None,
        "success_ci95": [round(v, 4) for v in wilson(ok, n)],
        "partial_rate": round(part / n, 4) if n else None,
        # the paper's "(partial success)" figure: success or partial
        "success_or_partial_rate": round(either / n, 4) if n else None,
        "silent_failure": silent,
        "silent_failure_rate": round(silent / n, 4) if n else None,
        "silent_failure_ci95": [round(v, 4) for v in wilson(silent, n)],
        "tree_outcomes": dict(Counter(r["outcome"] for r in rows)),
        "errors": sum(r["outcome"] == "error" for r in rows),
        "max_force_n": _stats([r["max_force_n"] for r in rows if r["outcome"] != "error"]),
        "max_torque_nm": _stats([r["max_torque_nm"] for r in rows if r["outcome"] != "error"]),
        "cycle_time_s": _stats([r["cycle_time_s"] for r in rows if r["outcome"] != "error"]),
        "failure_causes": dict(causes.most_common()),
        "safety_stops": dict(
            Counter(r["safety_stop"]["limit"] for r in rows if r.get("safety_stop")).most_common()
        ),
        "unsafe": sum(bool(r.get("unsafe")) for r in rows),
        "faults": fault_counts(rows, faults or []),
        **({"loop": loop} if (loop := loop_summary(rows)) else {}),  # a hardware backend's
    }


# FR3Robot.loop_report's (fr3/robot.py LoopStats: the tracking error by what the reference did)
LOOP_FIELDS = ("period_ms", "compute_ms", "tracking_moving_mm", "tracking_still_mm",
               "tracking_force_mm")  # fmt: skip


def loop_summary(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The hardware backend's 1 kHz loop over the trials that ran it (rows with a `loop`):
    cycles in all, and per field the median trial's p50, the worst trial's p99 and max.
    None when no trial ran through a backend (the simulated cell)."""
    loops = [r["loop"] for r in rows if r.get("loop")]
    if not loops:
        return None
    out: dict[str, Any] = {"trials": len(loops), "cycles": sum(lp["cycles"] for lp in loops)}
    for name in LOOP_FIELDS:
        had = [lp[name] for lp in loops if name in lp]
        if not had:  # a field an earlier run did not write
            continue
        p50 = [st["p50"] for st in had if math.isfinite(st["p50"])]
        worst = {k: [st[k] for st in had if math.isfinite(st[k])] for k in ("p99", "max")}
        out[name] = {
            "p50": round(float(np.median(p50)), 4) if p50 else None,
            "p99": max(worst["p99"], default=None),
            "max": max(worst["max"], default=None),
        }
    return out


def write_plots(rows: list[dict[str, Any]], run_dir: Path) -> list[str]:
    """`plots/summary.png`: outcomes, peak force and cycle time per trial."""
    plots = run_dir / "plots"
    plots.mkdir(exist_ok=True)
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), constrained_layout=True)
    labels = ["success", "partial", "fail"]
    counts = [
        sum(r["success"] for r in rows),
        sum(r["partial"] for r in rows),
        sum(not (r["success"] or r["partial"]) for r in rows),
    ]
    axes[0].bar(labels, counts, color=["tab:green", "tab:orange", "tab:red"])
    axes[0].set_title(f"ground-truth outcome ({len(rows)} trials)")
    axes[0].set_ylabel("trials")
    colour = ["tab:green" if r["success"] else "tab:orange" if r["partial"] else "tab:red"
              for r in rows]  # fmt: skip
    idx = [r["index"] for r in rows]
    axes[1].scatter(idx, [r["max_force_n"] for r in rows], c=colour, s=14)
    axes[1].set_title("peak |F| at the wrist per trial")
    axes[1].set_xlabel("trial")
    axes[1].set_ylabel("N")
    axes[2].scatter(idx, [r["cycle_time_s"] for r in rows], c=colour, s=14)
    axes[2].set_title("cycle time (robot clock)")
    axes[2].set_xlabel("trial")
    axes[2].set_ylabel("s")
    fig.savefig(plots / "summary.png", dpi=100)
    plt.close(fig)
    return ["plots/summary.png"]


def perception_line(perception: dict[str, Any] | None) -> str:
    """Which adapter perceived, and for the oracle the noise it ran under."""
    if not perception:
        return "not stated by the task spec"
    adapter = perception.get("adapter", "classical")
    if adapter != "oracle":
        return f"{adapter} adapter (no ground truth)"
    n = perception.get("noise") or {}
    bias = f", bias {n['bias_mm']} mm / {n['bias_deg']} deg" if "bias_mm" in n else ""
    return (
        f"oracle adapter (ground truth + noise): {n.get('distribution', 'gaussian')} "
        f"{n.get('trans_mm', 0)} mm / {n.get('rot_deg', 0)} deg per axis"
        f"{' (x, y, yaw only)' if n.get('axes') == 'planar' else ''}{bias}"
    )


def _pct(rate: float | None) -> str:
    return "-" if rate is None else f"{100 * rate:.0f} %"


def write_report(doc: dict[str, Any], plots: list[str], run_dir: Path) -> Path:
    """`report.md`: what ran (tree, task, noise, seeds, command), the numbers, each trial."""
    s = doc["summary"]
    lo, hi = s["success_ci95"]
    noise_line = perception_line(doc.get("perception"))
    seed = doc["seed"]
    variant = f"variant: `{doc['variant']}`, " if doc.get("variant") else ""
    lines = [
        f"# Evaluation: {Path(doc['tree']).stem} on {doc['task']}",
        "",
        f"- tree: `{doc['tree']}`, task: `{doc['task']}`, {variant}params: `{doc['params']}`",
        f"- trials: {doc['trials']}, seeds {seed}..{seed + doc['trials'] - 1}, "
        f"tick budget {doc['max_ticks']}",
        f"- perception: {noise_line}",
        *([f"- cell: `{doc['cell']}` (crux/cell_file.py)"] if doc.get("cell") else []),
        f"- command: `{doc['command']}`",
        f"- wall time: {doc['timing']['wall_s']} s with {doc['timing']['workers']} worker(s) "
        f"on {doc['timing']['machine']}",
        "",
        "## Summary",
        "",
        "| metric | value |",
        "|---|---|",
        f"| success | {s['success']}/{s['trials']} = {_pct(s['success_rate'])} "
        f"(95 % CI {_pct(lo)}-{_pct(hi)}) |",
        f"| partial success | {s['partial']}/{s['trials']} = {_pct(s['partial_rate'])} |",
        f"| success or partial | {_pct(s['success_or_partial_rate'])} |",
        f"| silent failure (tree SUCCESS, ground truth denies) | {_silent(s)} |",
        f"| tree outcomes | {s['tree_outcomes']} |",
        f"| peak force, N (mean / median / max) | {_triple(s['max_force_n'])} |",
        f"| peak torque, Nm (mean / median / max) | {_triple(s['max_torque_nm'])} |",
        f"| cycle time, s (mean / median / max) | {_triple(s['cycle_time_s'])} |",
        "",
        "## Why trials failed",
        "",
    ]
    causes = s["failure_causes"]
    lines += [f"- {n} x {cause}" for n, cause in grouped_causes(causes)] or ["- none"]
    lines += _safety_lines(doc)
    lines += _loop_lines(s.get("loop"))
    lines += ["", "## Plots", ""] + [f"![{p}]({p})" for p in plots]
    recordings = sorted(p.name for p in run_dir.glob("video-*.mp4"))
    if (run_dir / "trace.sqlite").is_file():
        recordings.append("trace.sqlite")
    if recordings:
        lines += ["", "## Recordings", ""] + [f"- [{name}]({name})" for name in recordings]
    rows = doc["rows"]
    listed = rows if len(rows) <= REPORT_TRIALS else [r for r in rows if not r["success"]]
    lines += ["", "## Trials", ""]
    if listed is not rows:
        lines += [
            f"{len(rows)} trials: the table lists the {len(listed)} that did not succeed"
            + (f", the first {REPORT_TRIALS} of them" if len(listed) > REPORT_TRIALS else "")
            + "; every trial is in [trials.csv](trials.csv).",
            "",
        ]
    lines += [
        "| # | seed | tree | success | partial | xy mm | depth mm | peak N | time s "
        "| failed node: reason |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in listed[:REPORT_TRIALS]:
        why = failure_cause(r) or ""
        lines.append(
            f"| {r['index']} | {r['seed']} | {r['outcome']} | {'yes' if r['success'] else 'no'} "
            f"| {'yes' if r['partial'] else 'no'} | {_num(r['xy_error_mm'])} "
            f"| {_num(r['depth_residual_mm'])} | {_num(r['max_force_n'])} "
            f"| {_num(r['cycle_time_s'])} | {why.replace('|', '/')} |"
        )
    path = run_dir / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def write_rows(rows: list[dict[str, Any]], run_dir: Path) -> Path:
    """`trials.csv`: one line per trial, every field of its row (lists and mappings as
    JSON) and `silent_failure` (see `silent_failure`), for a spreadsheet or pandas when
    report.md lists only the misses."""
    path = run_dir / "trials.csv"
    fields = [*rows[0], "silent_failure"] if rows else ["index"]
    with path.open("w", newline="") as out:
        writer = csv.DictWriter(out, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            cells = {k: json.dumps(v) if isinstance(v, list | dict) else v for k, v in row.items()}
            writer.writerow(cells | {"silent_failure": silent_failure(row)})
    return path


def loop_line(loop: dict[str, Any]) -> str:
    """One run's loop (FR3Robot.loop_report) in a line, as precise as the report's table."""
    period = loop["period_ms"]
    err = {name: loop[name] for name in LOOP_FIELDS[2:]}

    def p50_max(st: dict[str, float]) -> str:
        return " / ".join(_num(v if math.isfinite(v) else None) for v in (st["p50"], st["max"]))

    return (
        f"1 kHz loop: {loop['cycles']} cycles, period p50 {_num(period['p50'])} / p99 "
        f"{_num(period['p99'])} / max {_num(period['max'])} ms; tracking error p50 / max: "
        f"reference moving (the law's lag) {p50_max(err['tracking_moving_mm'])} mm, still "
        f"{p50_max(err['tracking_still_mm'])} mm, force mode "
        f"{p50_max(err['tracking_force_mm'])} mm"
    )


TRACKING_NOTE = (
    " The tracking error is the target minus the TCP that the impedance law acts on each cycle"
    " (force axes removed). While a move's 15 Hz reference slides, the compliant law lags it by"
    " design (about 2 v sqrt(inertia / stiffness) plus up to one period's step: 2 cm at a steady"
    " 0.1 m/s and 600 N/m, more at a move's peak speed), so read the arm's accuracy off the still"
    " reference's p50 (its tail is a move's lag decaying while the move settles) and contact off"
    " force mode."
)


def _loop_lines(loop: dict[str, Any] | None) -> list[str]:
    """The hardware backend's section: loop jitter (period), compute time, tracking error."""
    if loop is None:
        return []
    rows = {"period_ms": "cycle period, ms (jitter)", "compute_ms": "compute per cycle, ms",
            "tracking_moving_mm": "tracking error, reference moving (the law's lag), mm",
            "tracking_still_mm": "tracking error, reference still (settled, holding), mm",
            "tracking_force_mm": "tracking error in force mode (impedance axes), mm"}  # fmt: skip
    lines = [
        "",
        "## The FR3 backend's 1 kHz loop",
        "",
        f"{loop['cycles']} cycles in {loop['trials']} trial(s). Wall-clock times: in lock-step "
        "with the stand-in the period is how fast the plant steps, not the robot's clock."
        + (TRACKING_NOTE if any(name in loop for name in LOOP_FIELDS[2:]) else ""),
        "",
        "| | p50 (median trial) | p99 (worst trial) | max |",
        "|---|---|---|---|",
    ]
    for name, label in rows.items():
        if (st := loop.get(name)) is None:
            continue
        lines.append(f"| {label} | {_num(st['p50'])} | {_num(st['p99'])} | {_num(st['max'])} |")
    return lines


def _safety_lines(doc: dict[str, Any]) -> list[str]:
    """The safety section: stops per limit, each stop, unsafe trials, the fault table."""
    s = doc["summary"]
    rows = doc["rows"]
    lines = ["", "## Safety", "", f"- unsafe trials (a limit exceeded and not stopped): "
             f"{s.get('unsafe', 0)}"]  # fmt: skip
    stops = [r for r in rows if r.get("safety_stop")]
    lines += [f"- safety stops: {len(stops)} {s.get('safety_stops', {})}"]
    for r in stops:
        st = r["safety_stop"]
        lines.append(
            f"  - trial {r['index']} (seed {r['seed']}): {st['limit']} at t={st['time']} s: "
            f"{st['detail']}"
        )
    lines += [f"  - trial {r['index']} UNSAFE: {r['unsafe']}" for r in rows if r.get("unsafe")]
    counts = s.get("faults") or {}
    if counts:
        lines += [
            "",
            "## Faults",
            "",
            "| fault | trials | injected | recovered | aborted safely | silent failure | unsafe |",
            "|---|---|---|---|---|---|---|",
        ]
        for kind, c in counts.items():
            lines.append(
                f"| {kind} | {c['trials']} | {c['injected']} | {c['recovered']} "
                f"| {c['aborted_safely']} | {c['silent_failure']} | {c['unsafe']} |"
            )
        lines += [
            "",
            "Recovered: ground-truth success; aborted safely: the tree failed or the envelope "
            "stopped it with every limit kept; silent failure: tree SUCCESS, ground truth "
            "denies; unsafe: a limit exceeded without a stop (true readings).",
        ]
    return lines


def _silent(s: dict[str, Any]) -> str:
    """Count, rate to 0.1 % (a gate such as --max-silent 0.005 needs the decimal), interval."""
    lo, hi = s["silent_failure_ci95"]
    rate = s["silent_failure_rate"]
    pct = "-" if rate is None else f"{100 * rate:.1f} %"
    return f"{s['silent_failure']}/{s['trials']} = {pct} (95 % CI {_pct(lo)}-{_pct(hi)})"


def _num(v: float | None) -> str:
    return "-" if v is None else f"{v:.2f}"


def _triple(st: dict[str, float | None]) -> str:
    return " / ".join(_num(st[k]) for k in ("mean", "median", "max"))
