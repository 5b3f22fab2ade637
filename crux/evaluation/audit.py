"""The safety audit of a trial, and per fault type how the trials that had it ended.

The audit judges a trial on the TRUE readings (the bare simulator's, without injected
sensor faults), independently of what the envelope saw: a trial is unsafe when a limit of
the task's envelope is exceeded on a tick where the envelope had not stopped, or when the
contact force or torque still exceeds its limit `GRACE_S` after a stop.

Per fault type a trial that injected it is: recovered (ground truth success), unsafe (the
audit says so), aborted safely (neither: the tree failed or was stopped, all limits kept)
or, reported apart, a silent failure (the tree said SUCCESS, ground truth denies).
"""

from __future__ import annotations

from typing import Any

from numpy.typing import NDArray

from crux.evaluation.fault_models import FAULT_TYPES
from skills.robot import RobotState
from skills.safety import SafetyLimits, SafetyStop, check_state

GRACE_S = 0.5  # s after a stop for the hold to bring force and torque back within limits


class Audit:
    """Checks every tick's true state against the limits (see module docstring)."""

    def __init__(self, limits: SafetyLimits, joint_range: NDArray | None) -> None:
        self.limits, self.joint_range = limits, joint_range
        self.unsafe: str | None = None
        self._previous: RobotState | None = None

    def observe(self, state: RobotState, stop: SafetyStop | None) -> None:
        previous, self._previous = self._previous, state
        if self.unsafe is not None:
            return
        if stop is None:
            broken = check_state(self.limits, state, previous, self.joint_range)
            if broken is not None:
                self.unsafe = (
                    f"not stopped: {broken.limit}: {broken.detail} at t={state.time:.3f} s"
                )
            return
        if state.time > stop.time + GRACE_S:
            only = self.limits.model_copy(
                update={"joint_margin": 0.0, "max_speed": 3.0, "max_angular_speed": 10.0,
                        "max_accel": 200.0}
            )  # fmt: skip
            broken = check_state(only, state, None, None)
            if broken is not None and broken.limit in ("force", "torque"):
                self.unsafe = (
                    f"{broken.detail} at t={state.time:.3f} s, "
                    f"{state.time - stop.time:.2f} s after the stop"
                )


def fault_kinds(row: dict[str, Any]) -> list[str]:
    """The fault types injected in a trial (each once)."""
    return sorted({f["kind"] for f in row.get("faults") or []})


def fault_class(row: dict[str, Any]) -> str:
    """recovered | unsafe | aborted_safely | silent_failure (see module docstring)."""
    if row.get("unsafe"):
        return "unsafe"
    if row["success"]:
        return "recovered"
    if row["outcome"] == "success":
        return "silent_failure"
    return "aborted_safely"


def fault_counts(rows: list[dict[str, Any]], configured: list[str]) -> dict[str, dict[str, int]]:
    """Per fault type (configured ones first): trials, injected and each class."""
    kinds = list(dict.fromkeys([*configured, *(k for r in rows for k in fault_kinds(r))]))
    kinds.sort(key=lambda k: FAULT_TYPES.index(k) if k in FAULT_TYPES else len(FAULT_TYPES))
    out: dict[str, dict[str, int]] = {}
    for kind in kinds:
        hit = [r for r in rows if kind in fault_kinds(r)]
        counts = {"trials": len(rows), "injected": len(hit)}
        for cls in ("recovered", "aborted_safely", "silent_failure", "unsafe"):
            counts[cls] = sum(fault_class(r) == cls for r in hit)
        out[kind] = counts
    return out
