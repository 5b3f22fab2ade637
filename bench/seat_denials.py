"""What the seat checks of traced evaluations denied, and what ground truth says (issue 28, item 5).

Per run folder, one Markdown row: trials; ground-truth success with its 95 % Wilson interval;
silent failures (tree SUCCESS that ground truth denies) and their seeds; trials where the seat
probe denied (a `seat_height` leaf FAILED at least once: the re-press and the second probe, the
fallbacks a denied success now lets run, then ran) and how many of those ended a ground-truth
success; trials where a `covered` leaf FAILED; how the learned inserts ended
(`insert_endings.endings`: Q-check / goal test / timeout / other / halted); median cycle time
(simulated); wall time (results.json).
The checks are found by their node type in the trace's `nodes` table, so any tree's names
work; "-" where the run's tree has no such check (the trees before issue 28).

Usage: `.venv/bin/python bench/seat_denials.py RUN [RUN ...]`, each a `crux eval ... --trace`
run folder; prints one Markdown table.
"""

from __future__ import annotations

import json
import sqlite3
import sys
from collections import Counter
from pathlib import Path
from statistics import median

from insert_endings import KINDS, endings  # this folder: run as a script

from crux.evaluation.report import silent_failure, wilson

PROBE, COVERED = "seat_height", "covered"  # node types of the seat checks


def denied(run: Path, node_type: str) -> set[int] | None:
    """Trials where a node of this type FAILED at least once; None when the tree has none."""
    with sqlite3.connect(run / "trace.sqlite") as db:
        paths = {p for (p,) in db.execute("SELECT path FROM nodes WHERE type = ?", (node_type,))}
        if not paths:
            return None
        marks = ",".join("?" * len(paths))
        rows = db.execute(
            "SELECT DISTINCT trial FROM status_changes "
            f"WHERE new = 'FAILURE' AND path IN ({marks})",
            sorted(paths),
        )
        return {trial for (trial,) in rows}


def row(run: Path) -> str:
    """The run's Markdown row (trial i of the trace is row i of results.json)."""
    results = json.loads((run / "results.json").read_text())
    trials = results["rows"]
    ok_by_trial = {r["index"]: bool(r["success"]) for r in trials}
    n, ok = len(trials), sum(ok_by_trial.values())
    lo, hi = wilson(ok, n)
    silent = sorted(r["seed"] for r in trials if silent_failure(r))
    probe, covered = denied(run, PROBE), denied(run, COVERED)
    probed = "-" if probe is None else f"{len(probe)} ({sum(ok_by_trial[t] for t in probe)})"
    seeds = f" (seeds {', '.join(map(str, silent))})" if silent else ""
    kinds = Counter(k for ks in endings(run).values() for k in ks)
    cycle = median(r["cycle_time_s"] for r in trials if r["outcome"] != "error")
    return (
        f"| {run.name} | {n} | {ok} ({lo * 100:.1f}-{hi * 100:.1f} %) "
        f"| {len(silent)}{seeds} "
        f"| {probed} | {'-' if covered is None else len(covered)} "
        f"| {' / '.join(str(kinds[k]) for k in KINDS)} | {cycle:.1f} "
        f"| {results['timing']['wall_s'] / 60:.0f} |"
    )


def main(runs: list[Path]) -> None:
    print(
        "| run | trials | success (95 % CI) | silent (seeds) | probe denied (then ok) "
        "| covered denied | inserts: " + " / ".join(KINDS) + " | median cycle, s | wall, min |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for run in runs:
        print(row(run))


if __name__ == "__main__":
    main([Path(arg) for arg in sys.argv[1:]])
