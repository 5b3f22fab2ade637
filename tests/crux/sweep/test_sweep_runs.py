"""`crux sweep` on the real simulator at the smoke sizes: locally, SIGKILLed in the middle
of the second cell and run again on worker processes (it skips what was finished and
continues the half-collected dataset); then on a local Ray cluster started here with token
authentication (tests/support/ray_cluster.py), which retrains and re-evaluates to the same results
table."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from ray_cluster import ray_cluster

from crux.sweep.run import SweepResult, prepare, run_sweep
from crux.sweep.runners import JobOutcome
from crux.sweep.stages import DONE, done_record

pytestmark = pytest.mark.xdist_group("ray")  # one Ray cluster at a time (conftest.py)

SMOKE = Path("sweeps/smoke.yaml")
BIN = Path(sys.executable).parent
ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}


@pytest.fixture(scope="module")
def ray_address() -> Iterator[str]:
    """A one-node Ray cluster of 2 CPUs with token authentication, for this module only."""
    with ray_cluster(cpus=2) as address:
        yield address


@dataclass
class Interrupted:
    out: Path
    kept: int  # episodes of the second cell's dataset on disk when the sweep was killed
    finished: dict[str, bytes]  # the first cell's done.json files before the rerun
    seen: list[JobOutcome]  # what the rerun ran
    result: SweepResult


def _shards(folder: Path) -> int:
    return len(list((folder / "dataset" / "data" / "episodes").glob("*.hdf5")))


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory: pytest.TempPathFactory) -> Interrupted:
    """`crux sweep` (one worker: in its process) SIGKILLed while collecting the second cell,
    then run again with two spawned local workers."""
    out = tmp_path_factory.mktemp("local") / "sweep"
    proc = subprocess.Popen(
        [str(BIN / "crux"), "sweep", str(SMOKE), "--out", str(out)],
        env=ENV, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline = time.monotonic() + 100
    # Watched by what is on disk (not by keys computed here), then checked against the plan.
    while not (list(out.glob("eval/*/done.json")) and
               [t for t in out.glob("collect/*.tmp") if _shards(t)]):  # fmt: skip
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        assert time.monotonic() < deadline, "the first cell did not finish in time"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    plan = prepare(SMOKE, out)
    first, second = plan.cells
    second_collect = plan.jobs[second.jobs["collect"]]
    tmp = Path(second_collect.out + ".tmp")
    assert tmp.is_dir(), "the spec's trees or task changed while the sweep ran: rerun"
    kept = _shards(tmp)
    assert done_record(second_collect.out, second_collect.key) is None
    finished = {k: (Path(plan.jobs[k].out) / DONE).read_bytes() for k in first.jobs.values()}
    seen: list[JobOutcome] = []
    result = run_sweep(plan, workers=2, on_outcome=seen.append)
    return Interrupted(out, kept, finished, seen, result)


def test_a_killed_sweep_resumes_and_skips_the_finished_cell(interrupted: Interrupted) -> None:
    result, plan = interrupted.result, interrupted.result.plan
    first, second = plan.cells
    assert not result.failed, [o.error for o in result.failed]
    assert {o.job.key for o in interrupted.seen} == set(second.jobs.values())
    assert all(o.record and o.record["pid"] != os.getpid() for o in interrupted.seen)  # spawned
    for key, before in interrupted.finished.items():  # not run again, files untouched
        assert result.outcomes[key].record["skipped"]  # type: ignore[index]
        assert (Path(plan.jobs[key].out) / DONE).read_bytes() == before
    collect = result.outcomes[second.jobs["collect"]].record
    assert collect is not None and collect["metrics"]["resumed"]
    assert interrupted.kept in (1, 2)  # killed mid-collection: the committed episodes stayed
    assert collect["metrics"]["episodes_this_run"] == 2 - interrupted.kept
    assert collect["metrics"]["episodes"] == 2
    assert not list(interrupted.out.glob("*/*.tmp"))
    lines = (interrupted.out / "results.csv").read_text().splitlines()
    assert lines[0].startswith("cell,p,collect_episodes") and len(lines) == 3
    assert [line.split(",")[:2] for line in lines[1:]] == [["p=0.6", "0.6"], ["p=0.8", "0.8"]]
    assert all(line.endswith(",ok") for line in lines[1:])
    assert (interrupted.out / "plots" / "success_vs_p.png").stat().st_size > 1000


def test_ray_runs_the_stages_in_its_workers_to_the_same_results(
    interrupted: Interrupted, ray_address: str, tmp_path: Path
) -> None:
    """The datasets are copied from the local sweep (content-addressed stages travel between
    folders); training and evaluation run again on the cluster and give the same table."""
    out = tmp_path / "sweep"
    (out / "collect").mkdir(parents=True)
    for folder in (interrupted.out / "collect").iterdir():
        shutil.copytree(folder, out / "collect" / folder.name)
    plan = prepare(SMOKE, out)
    seen: list[JobOutcome] = []
    result = run_sweep(plan, ray_address=ray_address, on_outcome=seen.append)
    assert not result.failed, [o.error for o in result.failed]
    kinds = sorted(o.job.kind for o in seen)
    assert kinds == ["eval", "eval", "train", "train"], [(o.job.kind, o.record) for o in seen]
    for outcome in seen:
        assert outcome.record is not None and outcome.record["pid"] != os.getpid()
    for cell in plan.cells:
        train = result.outcomes[cell.jobs["train"]].record
        assert train is not None and train["inputs"]["dataset"] == cell.jobs["collect"]
        assert (Path(plan.jobs[cell.jobs["train"]].out) / "policy.safetensors").is_file()
    assert (out / "results.csv").read_text() == (interrupted.out / "results.csv").read_text()
