"""An evaluation: N seeded trials of one tree on one task, in K worker processes, into a
run folder `runs/<timestamp>-<tree>/` with `results.json`, `report.md` and plots.

Trial i runs with seed `seed + i`, so any trial can be rerun alone (`--seed S+i --trials 1`)
and the rows do not depend on K or on which worker ran what. Workers are spawned, not
forked: each builds its own MuJoCo model and rendering context.
"""

from __future__ import annotations

import json
import multiprocessing
import platform
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from crux.evaluation.report import summarise, write_plots, write_report
from crux.evaluation.trial import TrialResult, TrialSpec, run_trial

RUNS_DIR = Path("runs")


@dataclass(frozen=True)
class Evaluation:
    """What to evaluate and how; `base` is trial 0's spec (its seed is the first seed)."""

    base: TrialSpec
    trials: int
    workers: int = 1
    perception: dict[str, Any] | None = None  # the task's perception section as run
    command: str = ""
    extra: dict[str, Any] = field(default_factory=dict)
    faults: list[dict[str, Any]] = field(default_factory=list)  # the faults section as run
    safety: dict[str, Any] | None = None  # the task's safety section as run

    def specs(self, run_dir: Path) -> list[TrialSpec]:
        return [
            replace(self.base, index=i, seed=self.base.seed + i, run_dir=str(run_dir))
            for i in range(self.trials)
        ]


def oracle_noise(perception: dict[str, Any] | None) -> dict[str, Any] | None:
    """The noise model the oracle ran under; None when another adapter perceived."""
    if not perception or perception.get("adapter") != "oracle":
        return None
    return perception.get("noise") or {}


def new_run_dir(tree: str, root: Path = RUNS_DIR) -> Path:
    """`runs/<UTC timestamp>-<tree name>/`, made unique with a counter if needed."""
    stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    base = root / f"{stamp}-{Path(tree).stem}"
    path, k = base, 1
    while path.exists():
        k += 1
        path = base.with_name(f"{base.name}-{k}")
    path.mkdir(parents=True)
    return path


def evaluate(
    ev: Evaluation,
    run_dir: Path,
    on_result: Callable[[TrialResult], None] | None = None,
) -> dict[str, Any]:
    """Run every trial, write the run folder, return the results document."""
    run_dir.mkdir(parents=True, exist_ok=True)
    specs = ev.specs(run_dir)
    started = time.perf_counter()
    results: dict[int, TrialResult] = {}
    wall: dict[int, float] = {}
    if ev.workers <= 1:
        for spec in specs:
            t = time.perf_counter()
            results[spec.index] = run_trial(spec)
            wall[spec.index] = time.perf_counter() - t
            if on_result is not None:
                on_result(results[spec.index])
    else:
        spawn = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(ev.workers, mp_context=spawn) as pool:
            futures = {pool.submit(_timed, spec): spec.index for spec in specs}
            for future in as_completed(futures):
                result, seconds = future.result()
                results[result.index], wall[result.index] = result, seconds
                if on_result is not None:
                    on_result(result)
    rows = [results[i].row() for i in sorted(results)]
    doc = {
        "tree": ev.base.tree,
        "task": ev.base.task,
        "variant": ev.base.variant,
        "params": ev.base.params,
        "seed": ev.base.seed,
        "trials": ev.trials,
        "max_ticks": ev.base.max_ticks,
        "perception": ev.perception,
        "noise": oracle_noise(ev.perception),
        "safety": ev.safety,
        "faults": ev.faults,
        "summary": summarise(rows, [f["type"] for f in ev.faults]),
        "rows": rows,
        "timing": {
            "workers": ev.workers,
            "wall_s": round(time.perf_counter() - started, 2),
            "trial_wall_s": [round(wall[i], 2) for i in sorted(wall)],
            "machine": f"{platform.node()} {platform.machine()} python {platform.python_version()}",
        },
        "command": ev.command,
        **ev.extra,
    }
    (run_dir / "results.json").write_text(json.dumps(doc, indent=2) + "\n")
    plots = write_plots(rows, run_dir)
    write_report(doc, plots, run_dir)
    return doc


def _timed(spec: TrialSpec) -> tuple[TrialResult, float]:
    t = time.perf_counter()
    result = run_trial(spec)
    return result, time.perf_counter() - t
