"""Running one stage job: collect, train or eval through their Python entry points (in
whatever process the runner picked: no CLI subprocess, the results come back as data).

A stage works in `OUT/<stage>/<key>.tmp/` and, once complete, writes `done.json` there (its
inputs, key, metrics, wall time) and renames the folder to `OUT/<stage>/<key>/` (atomic on
POSIX). So a finished stage is exactly a folder with a `done.json` whose key matches, and a
crash loses at most the stage in flight; even less, as the tmp folder is resumed: collection
continues its dataset (every committed episode kept), training continues from its last
checkpoint (every 200 steps); an evaluation starts again.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from crux.sweep.grid import StageJob

DONE = "done.json"


def done_record(out: str | Path, key: str) -> dict[str, Any] | None:
    """The `done.json` of a finished stage with this key, else None."""
    path = Path(out) / DONE
    try:
        record = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return record if isinstance(record, dict) and record.get("key") == key else None


def _write_json(path: Path, value: dict[str, Any]) -> None:
    tmp = path.with_suffix(".json.tmp")
    with open(tmp, "w") as fh:
        json.dump(value, fh, indent=1)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _collect(job: StageJob, work: Path) -> dict[str, Any]:
    from crux.collect import CollectSpec, collect

    i = job.inputs
    dataset = work / "dataset"
    resume = (dataset / "data" / "metadata.json").exists()
    grown = not resume and job.upstream is not None
    if grown:  # grow a copy of the next smaller dataset
        assert job.upstream is not None  # what `grown` says
        copy = work / "dataset.copy"
        shutil.rmtree(copy, ignore_errors=True)
        shutil.copytree(Path(job.upstream) / "dataset", copy)
        os.replace(copy, dataset)  # a crash mid-copy never leaves a dataset with gaps
        resume = True
    spec = CollectSpec(i["tree"], i["task"], dict(i["params"]))
    progress = collect(spec, dataset, i["episodes"], workers=i["workers"], resume=resume,
                       first_seed=i["first_seed"])  # fmt: skip
    return {
        "episodes": progress.episodes,
        "successes": progress.successes,
        "success_rate": round(progress.success_rate, 4),
        "datapoints": progress.datapoints,
        "aborted": progress.aborted,
        "episodes_this_run": progress.session_episodes,
        "resumed": resume and not grown,
        "grown_from": i["grows"]["episodes"] if i["grows"] else None,
    }


def _train(job: StageJob, work: Path) -> dict[str, Any]:
    from skills.learning.config import TrainConfig
    from skills.learning.train import TrainJob, train

    i = job.inputs
    assert job.upstream is not None
    stem = work / "policy"
    resume = (stem.with_suffix(".train") / "resume.safetensors").is_file()
    config = TrainConfig(**i["config"])
    command = f"crux sweep (train stage {job.key}, first cell {job.label})"
    train_job = TrainJob(Path(job.upstream) / "dataset", stem, i["steps"], config,
                         seed=i["seed"], command=command)  # fmt: skip
    sidecar = train(train_job, resume=resume)
    q = sidecar["q_success_held_out"]
    return {
        "steps": sidecar["steps"],
        "transitions": sidecar["dataset_transitions"],
        "train_wall_s": sidecar["train_wall_s"],
        "critic_loss": sidecar["final_metrics"].get("critic_loss"),
        "q_precision": q.get("precision"),
        "q_recall": q.get("recall"),
        "resumed": resume,
    }


def _eval(job: StageJob, work: Path) -> dict[str, Any]:
    from crux.evaluation.campaign import Evaluation, evaluate
    from crux.evaluation.trial import TrialSpec
    from crux.problems import Problems, TreeInvalid
    from crux.task import load_task
    from crux.yaml_source import deep_merge

    i = job.inputs
    assert job.upstream is not None
    if work.exists():  # an interrupted evaluation: its rows are not resumable, start again
        shutil.rmtree(work)
    problems = Problems()
    task, _ = load_task(i["task"], problems)
    if task is None:
        raise TreeInvalid(list(problems))
    params = {**i["params"], "policy": str(Path(job.upstream) / "policy")}
    base = TrialSpec(tree=i["tree"], task=i["task"], seed=i["seed"], params=params,
                     overrides=i["overrides"], max_ticks=i["max_ticks"])  # fmt: skip
    perception = deep_merge(task, i["overrides"]).get("perception")
    command = f"crux sweep (eval stage {job.key}, first cell {job.label})"
    doc = evaluate(Evaluation(base, i["trials"], i["workers"], perception, command), work)
    s = doc["summary"]
    return {
        "trials": s["trials"],
        "success": s["success"],
        "success_rate": s["success_rate"],
        "success_ci95": s["success_ci95"],
        "partial_rate": s["partial_rate"],
        "silent_failure_rate": s["silent_failure_rate"],
        "errors": s["errors"],
        "max_force_n_median": (s["max_force_n"] or {}).get("median"),
    }


RUNNERS = {"collect": _collect, "train": _train, "eval": _eval}


def run_stage(job: StageJob) -> dict[str, Any]:
    """Run `job` unless its output is complete; returns its done record ("skipped": true
    when it was already there). Runs in whatever process the runner chose."""
    record = done_record(job.out, job.key)
    if record is not None:
        return {**record, "skipped": True}
    if Path.cwd() != Path(job.cwd):  # a Ray worker starts elsewhere
        os.chdir(job.cwd)
    work = Path(job.out + ".tmp")
    work.mkdir(parents=True, exist_ok=True)
    started, cpu = time.perf_counter(), time.process_time()
    metrics = RUNNERS[job.kind](job, work)
    record = {
        "key": job.key,
        "kind": job.kind,
        "inputs": job.inputs,
        "metrics": metrics,
        "wall_s": round(time.perf_counter() - started, 2),
        "cpu_s": round(time.process_time() - cpu, 2),  # this process only (not its workers)
        "host": f"{platform.node()} {platform.machine()} {os.cpu_count()} cpus",
        "pid": os.getpid(),
        "finished": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    _write_json(work / DONE, record)
    final = Path(job.out)
    if final.exists():  # a complete folder without our key (an older spec's): replaced
        shutil.rmtree(final)
    os.replace(work, final)
    fd = os.open(final.parent, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    return {**record, "skipped": False}
