"""An evaluation: N seeded trials of one tree on one task, in K worker processes or on a Ray
cluster, into a run folder `runs/<timestamp>-<tree>/` with `results.json`, `report.md`,
`trials.csv` and plots.

Trial i runs with seed `seed + i`, so any trial can be rerun alone (`--seed S+i --trials 1`)
and the rows do not depend on K, on the cluster, or on which worker ran what (crux/workers.py).

Nothing is lost on a crash: each finished trial's row is appended to `trials.jsonl` (flushed
and fsync'd) as it arrives, beside `evaluation.json` (what the rows depend on). `resume=True`
keeps the rows already there and runs only the missing trials, also to extend a run to more
trials; a resume with other settings is refused.
"""

from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Callable
from dataclasses import MISSING, asdict, dataclass, field, fields, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from crux.evaluation.report import summarise, write_plots, write_report, write_rows
from crux.evaluation.trial import TrialResult, TrialSpec, run_trial
from crux.workers import as_finished, pool

RUNS_DIR = Path("runs")
TRIALS_FILE = "trials.jsonl"  # one finished trial per line: {"row": ..., "wall_s": ...}
SETTINGS_FILE = "evaluation.json"


class ResumeError(ValueError):
    """The run folder holds trials of other settings: resuming would mix two evaluations."""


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

    def settings(self) -> dict[str, Any]:
        """What every row depends on (not the trial count: a resume may extend it)."""
        base = asdict(replace(self.base, run_dir=None))
        return {"base": base, "perception": self.perception, "faults": self.faults}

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


def _write_whole(path: Path, text: str) -> None:
    """Replace `path` in one step: a crash leaves the old file or the new, never half."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _with_new_fields(saved: dict[str, Any]) -> dict[str, Any]:
    """Saved settings with each TrialSpec field they predate at its default: an evaluation
    of an earlier version ran with what that field's default now means, so it resumes."""
    base = saved.get("base")
    if not isinstance(base, dict):
        return saved
    defaults = {f.name: f.default for f in fields(TrialSpec) if f.default is not MISSING}
    return {**saved, "base": {**json.loads(json.dumps(defaults)), **base}}


def _finished(run_dir: Path, settings: dict[str, Any]) -> dict[int, tuple[dict, float]]:
    """The trials already in `run_dir` (index -> row, wall s), after checking its settings."""
    saved = run_dir / SETTINGS_FILE
    if not saved.exists():
        return {}
    before = _with_new_fields(json.loads(saved.read_text()))
    now = json.loads(json.dumps(settings))  # as it would be saved: tuples become lists
    if before != now:
        changed = [k for k in now["base"] if before.get("base", {}).get(k) != now["base"][k]]
        changed += [k for k in ("perception", "faults") if before.get(k) != now[k]]
        raise ResumeError(
            f"{saved}: these trials ran with other settings ({', '.join(changed) or 'format'}); "
            "resume with the same command, or evaluate into a new --out folder"
        )
    done: dict[int, tuple[dict, float]] = {}
    path = run_dir / TRIALS_FILE
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                entry = json.loads(line)
            except json.JSONDecodeError:
                continue  # the line a crash cut short: that trial runs again
            done[entry["row"]["index"]] = (entry["row"], entry["wall_s"])
    return done


def evaluate(
    ev: Evaluation,
    run_dir: Path,
    on_result: Callable[[dict[str, Any]], None] | None = None,
    resume: bool = False,
    ray_address: str | None = None,
) -> dict[str, Any]:
    """Run every trial (with `resume`, only those not yet in `run_dir`), write the run folder,
    return the results document. `on_result` gets each row, the resumed ones first. Trials
    run in `ev.workers` local processes, or as tasks on the Ray cluster at `ray_address`."""
    run_dir.mkdir(parents=True, exist_ok=True)
    settings = ev.settings()
    done = _finished(run_dir, settings) if resume else {}
    done = {i: v for i, v in done.items() if i < ev.trials}
    _write_whole(run_dir / SETTINGS_FILE, json.dumps(settings, indent=1) + "\n")
    log = run_dir / TRIALS_FILE
    _write_whole(log, "".join(json.dumps({"row": r, "wall_s": w}) + "\n" for r, w in done.values()))
    specs = [spec for spec in ev.specs(run_dir) if spec.index not in done]
    started = time.perf_counter()
    rows_by_index = {i: row for i, (row, _) in done.items()}
    wall = {i: seconds for i, (_, seconds) in done.items()}
    with log.open("a") as out:

        def finished(result: TrialResult, seconds: float) -> None:
            row = result.row()
            rows_by_index[result.index], wall[result.index] = row, seconds
            out.write(json.dumps({"row": row, "wall_s": round(seconds, 2)}) + "\n")
            out.flush()
            os.fsync(out.fileno())
            if on_result is not None:
                on_result(row)

        if on_result is not None:
            for i in sorted(done):
                on_result(rows_by_index[i])
        with pool(ev.workers, ray_address if specs else None) as (jobs, inflight):
            for result, seconds in as_finished(jobs, _timed, specs, inflight):
                finished(result, seconds)
    rows = [rows_by_index[i] for i in sorted(rows_by_index)]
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
            "wall_s": round(time.perf_counter() - started, 2),  # this session's
            "resumed": len(done),  # trials kept from before (their wall in trial_wall_s)
            "trial_wall_s": [round(wall[i], 2) for i in sorted(wall)],
            "machine": f"{platform.node()} {platform.machine()} python {platform.python_version()}",
        },
        "command": ev.command,
        **ev.extra,
    }
    (run_dir / "results.json").write_text(json.dumps(doc, indent=2) + "\n")
    plots = write_plots(rows, run_dir)
    write_rows(rows, run_dir)
    write_report(doc, plots, run_dir)
    return doc


def _timed(spec: TrialSpec) -> tuple[TrialResult, float]:
    t = time.perf_counter()
    result = run_trial(spec)
    return result, time.perf_counter() - t
