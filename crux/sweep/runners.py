"""The scheduler that feeds a sweep's stage jobs, in dependency order, to wherever they run
(crux/workers.py: this process, local worker processes, or a Ray cluster).

The scheduler keeps at most `capacity` jobs in flight and always starts the ready job of the
earliest cell, later stages first (train before the next collect), so results arrive cell by
cell and an interrupted sweep has whole cells behind it. A stage that raises fails its cell
(and the cells that share the failed job); the other cells go on.
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from dataclasses import dataclass
from typing import Any

from crux.sweep.grid import STAGES, Plan, StageJob
from crux.sweep.stages import done_record, run_stage


@dataclass(frozen=True)
class JobOutcome:
    """A job's end: its done record, or the error that stopped it."""

    job: StageJob
    record: dict[str, Any] | None
    error: str | None = None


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
    plan: Plan, pool: Executor, capacity: int, on_outcome: Callable[[JobOutcome], None]
) -> dict[str, JobOutcome]:
    """Run every pending job of `plan`; returns each job's outcome, done ones included."""
    outcomes: dict[str, JobOutcome] = {}
    for job in plan.jobs.values():
        record = done_record(job.out, job.key)
        if record is not None:
            outcomes[job.key] = JobOutcome(job, {**record, "skipped": True})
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
                outcome = JobOutcome(job, None, f"not run: its {upstream.job.kind} stage failed")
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
                outcome = JobOutcome(job, future.result())
            except Exception as err:
                last = traceback.format_exception_only(err)[-1].strip()
                outcome = JobOutcome(job, None, last)
            outcomes[job.key] = outcome
            on_outcome(outcome)
    return outcomes
