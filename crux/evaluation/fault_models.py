"""The fault models: what an evaluation may inject, as users write it in a task file's
`faults:` section or a `crux eval --faults SPEC.yaml` file (the field names are theirs).

Skills never read faults: the task spec (`skills.task_spec.TaskSpec`) carries them as plain
data, and `crux.task.TaskFile` validates them against these models when the file is loaded.
The injectors read the parsed models: `crux.evaluation.fault_injection` (sensors, the cell,
commands) and `crux.evaluation.perception_faults`. A fault file has the `faults:` section as
its only key; `load_faults` reads it with the safe loader and reports `file:line:col`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, model_validator

from crux.problems import Problems
from crux.yaml_source import compose_file, locate, to_python
from skills.task_spec import Strict

Phase = Literal["start", "transport", "insertion"]
Window = tuple[float, float]


class TimedFault(Strict):
    """A fault that fires once, `delay` s (drawn uniformly in the window) after `phase` began:
    `start` (the run's start), `transport` (the part is grasped), `insertion` (the held part
    is within `near_mm` of the target)."""

    probability: float = Field(1.0, ge=0.0, le=1.0, description="chance a trial gets it")
    phase: Phase = "start"
    delay: Window = Field((0.0, 1.0), description="s after the phase began, uniform")
    near_mm: float = Field(30.0, gt=0.0, le=200.0, description="insertion: held-target distance")

    @model_validator(mode="after")
    def _window(self) -> TimedFault:
        lo, hi = self.delay
        if not 0.0 <= lo <= hi <= 600.0:
            raise ValueError(f"delay window [{lo}, {hi}] must satisfy 0 <= lo <= hi <= 600 s")
        return self


class PerceptionFault(Strict):
    """Affects perception calls: each call is hit with `probability`, at most `count` calls."""

    probability: float = Field(0.5, ge=0.0, le=1.0, description="chance per call")
    count: int = Field(1, ge=1, le=100, description="calls hit at most")


class PerceptionDropout(PerceptionFault):
    type: Literal["perception_dropout"]
    mode: Literal["no_mask", "rejected"] = "no_mask"


class PerceptionOutlier(PerceptionFault):
    type: Literal["perception_outlier"]
    trans_mm: Window = Field((20.0, 60.0), description="offset size, uniform, random direction")
    rot_deg: Window = Field((0.0, 30.0), description="rotation size, uniform, random axis")


class CameraDropout(PerceptionFault):
    """Frames arrive empty (all-zero colour and depth), as when a camera drops frames."""

    type: Literal["camera_dropout"]


class FTSpike(TimedFault):
    type: Literal["ft_spike"]
    force: float = Field(120.0, gt=0.0, le=1e4, description="N added along a random direction")
    duration: float = Field(0.1, gt=0.0, le=10.0, description="s")


class FTBiasDrift(TimedFault):
    type: Literal["ft_bias_drift"]
    rate: float = Field(5.0, gt=0.0, le=1000.0, description="N/s along a random direction")
    duration: float = Field(600.0, gt=0.0, le=600.0, description="s of drift, then it stays")


class FTDropout(TimedFault):
    type: Literal["ft_dropout"]
    mode: Literal["nan", "stale"] = "stale"
    duration: float = Field(1.0, gt=0.0, le=600.0, description="s without fresh readings")


class Slip(TimedFault):
    """The held part jumps in the fingers (sim only): `offset_mm` in the hand's x-z plane."""

    type: Literal["slip"]
    phase: Phase = "transport"
    offset_mm: Window = Field((2.0, 5.0), description="size of the jump, uniform")


class TargetPush(TimedFault):
    """The target is pushed aside (sim only): displaced `offset_mm` horizontally."""

    type: Literal["target_push"]
    phase: Phase = "insertion"
    offset_mm: Window = Field((1.0, 4.0), description="size of the displacement, uniform")


class BadAction(TimedFault):
    """One Cartesian command replaced by a broken one (as from a policy gone wrong)."""

    type: Literal["bad_action"]
    mode: Literal["nan", "huge_force", "far_target"] = "nan"


Fault = Annotated[
    PerceptionDropout
    | PerceptionOutlier
    | CameraDropout
    | FTSpike
    | FTBiasDrift
    | FTDropout
    | Slip
    | TargetPush
    | BadAction,
    Field(discriminator="type"),
]
FAULT_TYPES = (
    "perception_dropout",
    "perception_outlier",
    "camera_dropout",
    "ft_spike",
    "ft_bias_drift",
    "ft_dropout",
    "slip",
    "target_push",
    "bad_action",
)


def untagged(loc: tuple[str | int, ...]) -> tuple[str | int, ...]:
    """`loc` without the tags pydantic puts after a list index of a tagged union (`faults.0.slip`
    is item 0 of `faults`, a slip): they are not keys in the file."""
    return tuple(
        p
        for i, p in enumerate(loc)
        if not (i > 0 and isinstance(loc[i - 1], int) and p in FAULT_TYPES)
    )


class FaultFile(Strict):
    faults: list[Fault] = Field(min_length=1, max_length=32)


def load_faults(path: Path, problems: Problems) -> list[dict[str, Any]] | None:
    """The validated `faults` list of a fault file (plain data); None with problems."""
    shown = str(path)
    if not path.is_file():
        problems.at(shown, None, f"no fault spec {shown}")
        return None
    node = compose_file(path, shown, problems)
    if node is None:
        return None
    data = to_python(node, lambda s: s.value)
    try:
        parsed = FaultFile.model_validate(data)
    except ValidationError as err:
        for e in err.errors(include_url=False):
            loc = untagged(tuple(e["loc"]))
            extra = e["type"] == "extra_forbidden"
            where = ".".join(str(p) for p in loc)
            message = f"unknown key '{where}'" if extra else f"'{where}': {e['msg']}"
            problems.at(shown, locate(node, loc, extra), message)
        return None
    return [f.model_dump(mode="json") for f in parsed.faults]
