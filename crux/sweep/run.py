"""One sweep invocation: plan, lock the output folder, run what is missing, write the report."""

from __future__ import annotations

import fcntl
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from crux.sweep import report
from crux.sweep.grid import Plan, plan
from crux.sweep.runners import JobOutcome, pending, run_plan
from crux.sweep.spec import SweepSpec, load_sweep
from crux.workers import pool

RUNS_DIR = Path("runs")


class SweepBusy(RuntimeError):
    """Another sweep holds the folder's lock."""


def default_out(spec: SweepSpec) -> Path:
    """Stable, so that running the same command again resumes the sweep."""
    return RUNS_DIR / f"sweep-{spec.sweep}"


@contextmanager
def locked(out: Path) -> Iterator[None]:
    """One sweep at a time per folder (two would run the same stage into one tmp folder)."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / ".lock", "w") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise SweepBusy(f"{out}: another crux sweep is running on this folder") from None
        yield


@dataclass(frozen=True)
class SweepResult:
    plan: Plan
    outcomes: dict[str, JobOutcome]
    files: dict[str, Path]

    @property
    def failed(self) -> list[JobOutcome]:
        return [o for o in self.outcomes.values() if o.error]


def prepare(spec_file: Path, out: Path | None = None) -> Plan:
    """The validated plan of `spec_file` (TreeInvalid with every problem otherwise)."""
    spec = load_sweep(spec_file)
    return plan(spec, out if out is not None else default_out(spec))


def run_sweep(
    the_plan: Plan,
    workers: int = 1,
    ray_address: str | None = None,
    on_outcome: Callable[[JobOutcome], None] | None = None,
) -> SweepResult:
    """Run the plan's pending jobs and write results.csv / results.md / timing.json / plots."""
    started = time.perf_counter()
    with locked(the_plan.out):
        todo = bool(pending(the_plan))  # nothing to do: no pool, no cluster connection
        with pool(workers if todo else 1, ray_address if todo else None) as (jobs, capacity):
            outcomes = run_plan(the_plan, jobs, capacity, on_outcome or (lambda o: None))
        files = report.write(the_plan, outcomes, time.perf_counter() - started)
    return SweepResult(the_plan, outcomes, files)
