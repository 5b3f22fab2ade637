"""The critical segment: the contact-rich part of a task, defined once.

A task spec's `critical_segment:` block (`tasks/<task>/task.yaml`) is a `CriticalSegment`; a
tree passes the whole block to the leaves that run the segment (`explore_insert`,
`learned_insert`, `planned_insert`: `segment: "${task.critical_segment}"`), which hand it on
to their skill (`skills.explore`, `skills.insert`). Each quantity has one name and one
definition here; the Gymnasium env of the segment (`sim.envs.insert_env`), which runs without
a task, declares its fields with the same names and types (the `Annotated` aliases below), so
its defaults stand in for a task's.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import Field

from skills.user_model import UserModel

SuccessEpsilon = Annotated[
    float, Field(gt=0.0, le=0.01, description="m of the TCP from its goal that count as success")
]
ForceThreshold = Annotated[
    float,
    Field(
        gt=0.0,
        le=100.0,
        description="N that mean contact: the touch stops, the insert's z turns to force",
    ),
]
InsertForce = Annotated[
    float, Field(gt=0.0, le=70.0, description="N pressed along -z in contact (at a_z = -1)")
]
MaxSteps = Annotated[
    int,
    Field(
        gt=0,
        le=10_000,
        description="ticks (15 Hz) of the segment: the learned insert's timeout, "
        "pi_explore's truncation",
    ),
]
PressSpeed = Annotated[
    float | None,
    Field(
        gt=0.0,
        le=0.5,
        description="m/s a part the learned insert presses sinks at most once it drops in "
        "(damps the press); None: the controller's damping",
    ),
]


class SafeSphere(UserModel):
    """The region of the critical segment, centred relative to the target object (m)."""

    centre: tuple[float, float, float]
    radius: float = Field(gt=0.0, le=0.5)


class ActionBounds(UserModel):
    """What an action of |a| = 1 moves in one tick (15 Hz)."""

    translation: float = Field(gt=0.0, le=0.05, description="m per step")
    rotation: float = Field(gt=0.0, le=0.5, description="rad per step")


class CriticalSegment(UserModel):
    """The critical segment's parameters (SI units), as `critical_segment:` in a task spec."""

    safe_sphere: SafeSphere
    success_epsilon: SuccessEpsilon
    seat_travel: float | None = Field(
        None,
        gt=0.0,
        le=0.05,
        description="m down after first contact that means seated (parts that click); "
        "None: the estimated goal height decides",
    )
    force_threshold: ForceThreshold
    max_force: float = Field(40.0, gt=0.0, le=200.0, description="N: the contact guard halts")
    insert_force: InsertForce
    max_steps: MaxSteps
    action_bounds: ActionBounds
    velocity: float = Field(
        gt=0.0,
        le=0.2,
        description="m/s of the segment's free motion: the planned insert's descent before "
        "contact, pi_explore's greedy and pull-back speed",
    )
    press_speed: PressSpeed = None


def renamed(data: Any, names: Mapping[str, str], owner: str) -> Any:
    """`data` unchanged, or a clear error when it uses a name this module replaced: `names`
    maps each old key to what to write instead (a before-validator of `owner`'s model)."""
    if isinstance(data, Mapping):
        for old in data:
            if old in names:
                raise ValueError(f"{owner}: '{old}' is now {names[old]}")
    return data
