"""Where stage jobs run: this process, local worker processes, or a Ray cluster; and the
scheduler that feeds them in dependency order.

The scheduler keeps at most `capacity` jobs in flight and always starts the ready job of the
earliest cell, later stages first (train before the next collect), so results arrive cell by
cell and an interrupted sweep has whole cells behind it. A stage that raises fails its cell
(and the cells that share the failed job); the other cells go on.

Local workers are spawned processes (each builds its own MuJoCo model and GL context, as in
`crux collect` / `crux eval`); one worker runs the jobs in this process. With Ray each job is
a task of one CPU; the output folder and the project must be at the same path on every node
(a shared file system: the jobs read and write `OUT/` and the trees by path).
"""

from __future__ import annotations

import multiprocessing
import traceback
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from crux.cluster import connect
from crux.sweep.grid import STAGES, Plan, StageJob
from crux.sweep.stages import done_record, run_stage


@dataclass(frozen=True)
class Outcome:
    """A job's end: its done record, or the error that stopped it."""

    job: StageJob
    record: dict[str, Any] | None
    error: str | None = None


class _InProcess(Executor):
    """Runs each job when it is submitted (one worker, no extra process)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        future: Future[Any] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as err:  # reported through the future, like a pool's
            future.set_exception(err)
        return future


class _Ray(Executor):
    """Submits to a Ray cluster; ObjectRef.future() gives the concurrent.futures view."""

    def __init__(self, address: str) -> None:
        ray = connect(address)
        self._ray = ray
        self._task = ray.remote(num_cpus=1, max_retries=0)(run_stage)

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        assert fn is run_stage, "only stage jobs travel to the cluster"
        return self._task.remote(*args).future()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._ray.shutdown()

    def capacity(self) -> int:
        return max(1, int(self._ray.cluster_resources().get("CPU", 1)))


@contextmanager
def executor(workers: int, ray_address: str | None) -> Iterator[tuple[Executor, int]]:
    """(executor, jobs to keep in flight) for the CLI's --workers / --ray."""
    if ray_address:
        ray = _Ray(ray_address)
        try:
            yield ray, workers if workers > 1 else ray.capacity()
        finally:
            ray.shutdown()
    elif workers <= 1:
        yield _InProcess(), 1
    else:
        spawn = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(workers, mp_context=spawn) as pool:
            yield pool, workers


def _priority(plan: Plan) -> dict[str, tuple[int, int]]:
    """Job key -> (first cell needing it, -stage index): earliest cell, latest stage first."""
    order: dict[str, tuple[int, int]] = {}
    for cell in plan.cells:
        for i, kind in enumerate(STAGES):
            order.setdefault(cell.jobs[kind], (cell.index, -i))
    return order


def pending(plan: Plan) -> list[StageJob]:
    """The jobs whose output is not complete yet."""
    return [j for j in plan.jobs.values() if done_record(j.out, j.key) is None]


def run_plan(
    plan: Plan, pool: Executor, capacity: int, on_outcome: Callable[[Outcome], None]
) -> dict[str, Outcome]:
    """Run every pending job of `plan`; returns each job's outcome, done ones included."""
    outcomes: dict[str, Outcome] = {}
    for job in plan.jobs.values():
        record = done_record(job.out, job.key)
        if record is not None:
            outcomes[job.key] = Outcome(job, {**record, "skipped": True})
    priority = _priority(plan)
    waiting = sorted((j for j in plan.jobs.values() if j.key not in outcomes),
                     key=lambda j: priority[j.key])  # fmt: skip
    flying: dict[Future[dict[str, Any]], StageJob] = {}
    while waiting or flying:
        for job in list(waiting):
            if len(flying) >= capacity:
                break
            need = job.needs
            if need is not None and need not in outcomes:
                continue  # its input is still being made
            waiting.remove(job)
            upstream = outcomes.get(need) if need is not None else None
            if upstream is not None and upstream.record is None:
                outcome = Outcome(job, None, f"not run: its {upstream.job.kind} stage failed")
                outcomes[job.key] = outcome
                on_outcome(outcome)
                continue
            flying[pool.submit(run_stage, job)] = job
        if not flying:
            continue  # the loop above settled blocked jobs; look again
        finished, _ = wait(flying, return_when=FIRST_COMPLETED)
        for future in finished:
            job = flying.pop(future)
            try:
                outcome = Outcome(job, future.result())
            except Exception as err:
                last = traceback.format_exception_only(err)[-1].strip()
                outcome = Outcome(job, None, last)
            outcomes[job.key] = outcome
            on_outcome(outcome)
    return outcomes
