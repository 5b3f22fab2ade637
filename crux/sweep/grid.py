"""A sweep's plan: its cells (one per combination of axis values) and the stage jobs they need.

Stage jobs are content-addressed: a job's key is the sha256 of everything it reads (its
parameters, the bytes of its tree and task files, the key of the stage it consumes), and its
output lives in `OUT/<stage>/<key>/`. Cells that need the same stage share one job: the
sensing axis trains three policies on one dataset; two noise levels evaluate one policy twice
unless the collection is told the noise too (`collect.noise_param`). Code changes are not in
the key: after changing the learner or the sim, sweep into a new `--out`.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from crux.sweep.spec import SweepSpec, collect_params, noise_overrides, train_config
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
    needs: str | None  # key of the job whose output this one reads
    upstream: str | None  # that job's `out`
    cwd: str  # where the inputs' relative paths (trees, tasks/NAME) resolve
    label: str  # the first cell that needs it, for progress lines

    @property
    def units(self) -> int:
        """Episodes to collect, steps to train or trials to run (what its cost scales with)."""
        i = self.inputs
        if self.kind == "collect":
            return i["episodes"] - (i["grows"]["episodes"] if i["grows"] else 0)
        return int(i["steps"] if self.kind == "train" else i["trials"])


@dataclass(frozen=True)
class Cell:
    index: int
    values: dict[str, Any]  # axis -> value, in AXES order
    jobs: dict[Stage, str]  # stage -> job key

    @property
    def name(self) -> str:
        text = lambda v: f"{v:g}" if isinstance(v, float) else str(v)  # noqa: E731
        return " ".join(f"{a}={text(v)}" for a, v in self.values.items()) or "base"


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
    """Every cell of the grid and the distinct stage jobs behind them.

    Along an `episodes` axis a dataset grows from the next smaller one (a copy, then collect
    resumes it: seeds continue after the largest committed one), so 100, 200 ... 1000
    episodes cost 1000 collected episodes, not 5500.
    """
    cwd = (cwd or Path.cwd()).resolve()
    out = out.resolve()
    task_sha = file_sha(task_path(spec.task))
    axes = spec.grid.axes()
    jobs: dict[str, StageJob] = {}
    c, t, e = spec.collect, spec.train, spec.eval

    def add(kind: Stage, inputs: dict[str, Any], needs: str | None, label: str) -> str:
        hashed = {k: v for k, v in inputs.items() if not (kind == "eval" and k == "workers")}
        key = job_key(hashed)
        if key not in jobs:
            upstream = jobs[needs].out if needs is not None else None
            jobs[key] = StageJob(kind, key, inputs, str(out / kind / key), needs, upstream,
                                 str(cwd), label)  # fmt: skip
        return key

    def collect(values: dict[str, Any], episodes: int, label: str) -> str:
        smaller = [n for n in axes.get("episodes", []) if n < episodes]
        grows = None
        if smaller:
            below = max(smaller)
            grows = {"key": collect(values, below, label), "episodes": below}
        inputs = {
            "stage": "collect",
            "task": spec.task,
            "task_sha256": task_sha,
            "tree": c.tree,
            "tree_sha256": file_sha(c.tree),
            "params": collect_params(c, values, values.get("noise_mm", e.noise_mm)),
            "episodes": episodes,
            "first_seed": values.get("seed", spec.seed) * c.seed_stride,
            "workers": c.workers,  # in flight together: which seeds abort can differ
            "grows": grows,
        }
        return add("collect", inputs, grows["key"] if grows else None, label)

    cells: list[Cell] = []
    for index, combo in enumerate(itertools.product(*axes.values())):
        values = dict(zip(axes, combo, strict=True))
        label = Cell(index, values, {}).name
        dataset = collect(values, values.get("episodes", c.episodes), label)
        sensing = values.get("sensing", t.sensing)
        train = {
            "stage": "train",
            "dataset": dataset,
            "steps": values.get("steps", t.steps),
            "seed": values.get("seed", spec.seed),
            "sensing": sensing,
            "config": train_config(t, sensing).model_dump(mode="json"),
        }
        policy = add("train", train, dataset, label)
        evaluation = {
            "stage": "eval",
            "policy": policy,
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
        keys: dict[Stage, str] = {
            "collect": dataset,
            "train": policy,
            "eval": add("eval", evaluation, policy, label),
        }
        cells.append(Cell(index, values, keys))
    return Plan(spec, out, cells, jobs)
