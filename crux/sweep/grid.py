"""A sweep's plan: its cells (one per combination of axis values) and the stage jobs they need.

Stage jobs are content-addressed: a job's key is the sha256 of everything it reads (its
parameters, the bytes of its tree and task files, the key of the stage it consumes), and its
output lives in `OUT/<stage>/<key>/`. Cells that need the same stage share one job: at two
noise levels the same dataset and policy are evaluated twice, never collected twice. Code
changes are not in the key: after changing the learner or the sim, sweep into a new `--out`.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from crux.sweep.spec import SweepSpec, noise_overrides, train_config
from crux.task import task_path

Stage = Literal["collect", "train", "eval"]
STAGES: tuple[Stage, ...] = ("collect", "train", "eval")


@dataclass(frozen=True)
class StageJob:
    """One stage of one or more cells (plain data: it travels to worker processes and Ray)."""

    kind: Stage
    key: str
    inputs: dict[str, Any]
    out: str  # absolute: OUT/<kind>/<key>
    upstream: str | None  # the consumed stage's `out` (collect: None)
    cwd: str  # where the inputs' relative paths (trees, tasks/NAME) resolve
    label: str  # the first cell that needs it, for progress lines

    @property
    def needs(self) -> str | None:
        """The key of the job this one consumes."""
        return self.inputs.get("dataset") or self.inputs.get("policy")


@dataclass(frozen=True)
class Cell:
    index: int
    values: dict[str, Any]  # axis -> value, in AXES order
    jobs: dict[Stage, str]  # stage -> job key

    @property
    def name(self) -> str:
        return " ".join(f"{a}={v}" for a, v in self.values.items()) or "base"


@dataclass(frozen=True)
class Plan:
    spec: SweepSpec
    out: Path
    cells: list[Cell]
    jobs: dict[str, StageJob]  # by key, in first-needed order


def file_sha(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def job_key(inputs: dict[str, Any]) -> str:
    text = json.dumps(inputs, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def plan(spec: SweepSpec, out: Path, cwd: Path | None = None) -> Plan:
    """Every cell of the grid and the distinct stage jobs behind them."""
    cwd = (cwd or Path.cwd()).resolve()
    out = out.resolve()
    task_sha = file_sha(task_path(spec.task))
    axes = spec.grid.axes()
    cells: list[Cell] = []
    jobs: dict[str, StageJob] = {}
    c, t, e = spec.collect, spec.train, spec.eval
    for index, combo in enumerate(itertools.product(*axes.values())):
        values = dict(zip(axes, combo, strict=True))
        seed = values.get("seed", spec.seed)
        collect = {
            "stage": "collect",
            "task": spec.task,
            "task_sha256": task_sha,
            "tree": c.tree,
            "tree_sha256": file_sha(c.tree),
            "params": {**c.params, "p": values.get("p", c.p)},
            "episodes": values.get("episodes", c.episodes),
            "first_seed": seed * c.seed_stride,
            "workers": c.workers,  # in flight together: which seeds abort can differ
        }
        sensing = values.get("sensing", t.sensing)
        train = {
            "stage": "train",
            "dataset": job_key(collect),
            "steps": values.get("steps", t.steps),
            "seed": seed,
            "sensing": sensing,
            "config": train_config(t, sensing).model_dump(mode="json"),
        }
        evaluation = {
            "stage": "eval",
            "policy": job_key(train),
            "task": spec.task,
            "task_sha256": task_sha,
            "tree": e.tree,
            "tree_sha256": file_sha(e.tree),
            "params": e.params,
            "overrides": noise_overrides(e, values.get("noise_mm", e.noise_mm)),
            "trials": e.trials,
            "seed": e.seed,
            "max_ticks": e.max_ticks,
            "workers": e.workers,  # rows do not depend on it, but it travels with the job
        }
        keys: dict[Stage, str] = {}
        upstream = None
        for kind, inputs in zip(STAGES, (collect, train, evaluation), strict=True):
            hashed = {k: v for k, v in inputs.items() if not (kind == "eval" and k == "workers")}
            key = job_key(hashed)
            keys[kind] = key
            stage_out = str(out / kind / key)
            if key not in jobs:
                cell = Cell(index, values, {})
                jobs[key] = StageJob(kind, key, inputs, stage_out, upstream, str(cwd), cell.name)
            upstream = stage_out
        cells.append(Cell(index, values, keys))
    return Plan(spec, out, cells, jobs)
