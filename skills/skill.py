"""What every skill returns from `tick()` and the halt path they share.

A skill holds its state across ticks and never blocks: `start(...)` arms it, each `tick()`
sends at most one command and returns RUNNING, SUCCESS or FAILURE (with a reason a person
understands), `halt()` stops it and leaves the robot holding its current pose.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

from skills.robot import CartesianCommand, Robot


class Status(StrEnum):
    RUNNING = "running"
    SUCCESS = "success"
    FAILURE = "failure"


@dataclass(frozen=True)
class Result:
    status: Status
    reason: str = ""

    @property
    def done(self) -> bool:
        return self.status != Status.RUNNING


RUNNING = Result(Status.RUNNING)
SUCCESS = Result(Status.SUCCESS)


def failure(reason: str) -> Result:
    return Result(Status.FAILURE, reason)


def success(note: str = "") -> Result:
    return Result(Status.SUCCESS, note)


class Skill:
    """Base of the robot skills: the shared halt path (hold the pose where the TCP is now)."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot

    def tick(self) -> Result:
        """One control period's work (at most one command); every skill defines it."""
        raise NotImplementedError

    def halt(self) -> None:
        """Stop: command the current TCP pose with plain impedance (no force axes)."""
        self.robot.command(CartesianCommand.hold(self.robot.state()))
