"""Leaves that need no robot: timing, logging, blackboard flags, fixed outcomes.

They are useful in real trees (wait for a settle time, set a flag after a grasp, check it in
a guard) and are the building blocks of the executive's own tests.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Literal

from py_trees.common import Status
from pydantic import Field, JsonValue, model_validator

from behaviours.context import RunContext
from behaviours.leaf import Leaf, LeafConfig, NoParams, log
from behaviours.ports import Input, Output, Port
from behaviours.registry import leaf

# A blackboard key: identifiers, optionally namespaced with '/'. No dots: py_trees reads
# dots as attribute access on the stored value.
KEY_PATTERN = r"^/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$"
EPS = 1e-9  # tolerance on clock comparisons: tick times are n / rate in floating point


class WaitConfig(LeafConfig):
    seconds: float = Field(ge=0.0, le=3600.0, description="how long to stay RUNNING, tree time")


@leaf("wait")
class Wait(Leaf[WaitConfig]):
    """RUNNING until `seconds` of tree/robot time have passed, then SUCCESS."""

    Config = WaitConfig

    def initialise(self) -> None:
        self._until = self.context.now() + self.config.seconds

    def update(self) -> Status:
        if self.context.now() >= self._until - EPS:
            return Status.SUCCESS
        self.feedback_message = f"{self._until - self.context.now():.2f} s left"
        return Status.RUNNING

    def halt(self) -> None:
        log.info("%s: halted with %.2f s left", self.path, self._until - self.context.now())


class LogConfig(LeafConfig):
    message: str = Field(min_length=1, description="text to log; may reference ${task...}")
    level: Literal["debug", "info", "warning", "error"] = "info"


@leaf("log")
class Log(Leaf[LogConfig]):
    """Log a message on the `crux.tree` logger and succeed."""

    Config = LogConfig

    def update(self) -> Status:
        log.log(_LEVELS[self.config.level], "%s: %s", self.path, self.config.message)
        self.feedback_message = self.config.message
        return Status.SUCCESS


_LEVELS = {"debug": 10, "info": 20, "warning": 30, "error": 40}


class SetConfig(LeafConfig):
    key: str = Field(pattern=KEY_PATTERN, description="blackboard key")
    value: JsonValue = Field(description="value to store (any YAML scalar, list or mapping)")


@leaf("set")
class Set(Leaf[SetConfig]):
    """Write `value` under `key` on the blackboard and succeed."""

    Config = SetConfig
    ports = (Output("output", "{key}", "the key written"),)

    def update(self) -> Status:
        self.write(self.config.key, self.config.value)
        return Status.SUCCESS


_COMPARISONS = ("equals", "not_equals", "less_than", "greater_than")


class CheckConfig(LeafConfig):
    """Exactly one comparison; with none, the key must merely exist."""

    key: str = Field(pattern=KEY_PATTERN, description="blackboard key")
    equals: JsonValue = None
    not_equals: JsonValue = None
    less_than: float | None = None
    greater_than: float | None = None

    @model_validator(mode="after")
    def _one_comparison(self) -> CheckConfig:
        given = [c for c in _COMPARISONS if c in self.model_fields_set]
        if len(given) > 1:
            raise ValueError(f"give at most one of {', '.join(_COMPARISONS)}; got {given}")
        return self


@leaf("check")
class Check(Leaf[CheckConfig]):
    """SUCCESS if the blackboard value passes the comparison, FAILURE (with why) if not."""

    Config = CheckConfig
    ports = (Input("input", "{key}", "the key compared"),)

    @classmethod
    def ports_of(cls, config: LeafConfig) -> tuple[Port, ...]:
        """Without a comparison `check` tests whether the key is set: it may be unset."""
        assert isinstance(config, CheckConfig)
        compares = any(c in config.model_fields_set for c in _COMPARISONS)
        return (replace(cls.ports[0], required=compares, proven=True),)

    def update(self) -> Status:
        key = self.config.key
        try:
            value: Any = self.read(key)
        except KeyError:
            return self.fail(f"blackboard key '{key}' is not set")
        given = [c for c in _COMPARISONS if c in self.config.model_fields_set]
        if not given:
            return Status.SUCCESS
        op = given[0]
        expected = getattr(self.config, op)
        try:
            ok = {
                "equals": lambda: value == expected,
                "not_equals": lambda: value != expected,
                "less_than": lambda: value < expected,
                "greater_than": lambda: value > expected,
            }[op]()
        except TypeError:
            return self.fail(f"'{key}' is {value!r}, not comparable with {expected!r}")
        if ok:
            return Status.SUCCESS
        return self.fail(f"'{key}' is {value!r}, expected {op.replace('_', ' ')} {expected!r}")


@leaf("succeed")
class Succeed(Leaf[NoParams]):
    """SUCCESS at once."""

    def update(self) -> Status:
        return Status.SUCCESS


class FailConfig(LeafConfig):
    reason: str = Field(default="fail node reached", min_length=1)


@leaf("fail")
class Fail(Leaf[FailConfig]):
    """FAILURE at once, with `reason` as the failure reason."""

    Config = FailConfig

    def update(self) -> Status:
        return self.fail(self.config.reason)


class RunningConfig(LeafConfig):
    ticks: int = Field(ge=0, le=1_000_000, description="ticks to stay RUNNING")
    then: Literal["success", "failure"] = "success"


@leaf("running")
class Running(Leaf[RunningConfig]):
    """RUNNING for `ticks` ticks, then `then`; counts its starts and halts (for tests)."""

    Config = RunningConfig

    def __init__(self, name: str, config: RunningConfig, context: RunContext) -> None:
        super().__init__(name, config, context)
        self.starts = 0
        self.halts = 0
        self._count = 0

    def initialise(self) -> None:
        self.starts += 1
        self._count = 0

    def update(self) -> Status:
        if self._count < self.config.ticks:
            self._count += 1
            self.feedback_message = f"tick {self._count}/{self.config.ticks}"
            return Status.RUNNING
        if self.config.then == "failure":
            return self.fail(f"failed after {self.config.ticks} ticks, as configured")
        return Status.SUCCESS

    def halt(self) -> None:
        self.halts += 1
        log.info("%s: halted after %d of %d ticks", self.path, self._count, self.config.ticks)
