"""The tree language's own node types: composites, decorators and the subtree include.

They are entries of the one node table (`behaviours.registry.Registry`), beside the leaves:
a name is taken by being registered. Each construct has a pydantic config (its parameters,
validated and rendered into the JSON Schema exactly like a leaf's), its child slots (a list
of `Children` or named `Child` nodes, or `include` for `file` + `params`) and a builder onto
py_trees or `behaviours/`. A construct's config checks what depends on its children
(`ConstructConfig.child_problems`), so the compiler reads structure and never a type name.

A new construct is one more `Construct(...)` in `CONSTRUCTS`; nothing else lists them.
"""

from __future__ import annotations

from typing import Annotated, Literal

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status
from pydantic import Field, JsonValue, field_validator

from behaviours import ports
from behaviours.basic import KEY_PATTERN
from behaviours.collection import Record
from behaviours.conditions import Value, parse_condition
from behaviours.context import RunContext
from behaviours.control import AsyncSequence, IfThenElse, Switch, TryCatch, WhileDoElse, matches
from behaviours.decorators import (
    Delay,
    Guard,
    Precondition,
    RetryForever,
    RunOnce,
    Subtree,
    Timeout,
)
from behaviours.parallel import Decide, Parallel, ParallelAll
from behaviours.registry import Builder, Child, Children, Construct, ConstructConfig
from behaviours.script import ConditionText
from behaviours.sequence import SequenceWithMemory

ONE_CHILD = (Child(),)
CHILDREN = (Children(),)


class NoConfig(ConstructConfig):
    pass


Threshold = Literal["all", "one"] | int


class _Thresholds(ConstructConfig):
    def child_problems(self, children: int) -> list[tuple[str, str]]:
        """A threshold must count 1 to `children` children."""
        found: list[tuple[str, str]] = []
        for key in [k for k in ("success", "failure") if k in type(self).model_fields]:
            value = threshold(getattr(self, key), children)
            if not 1 <= value <= children:
                found.append(
                    (key, f"`{key}` threshold {value} is outside 1..{children} (the children)")
                )
        return found


class ParallelConfig(_Thresholds):
    success: Threshold = Field(default="all", description="children that must succeed")
    failure: Threshold = Field(default="one", description="children whose failure fails it")
    decide: Decide = Field(
        default="each_child",
        description="each_child: check the thresholds after each child and stop there "
        "(BT.CPP); after_all: tick every unfinished child, then check success first",
    )


class ParallelAllConfig(_Thresholds):
    failure: Threshold = Field(
        default=1, description="failed children (of all, once all finished) that fail it"
    )


Forever = Literal["forever"]  # BT.CPP's -1: a word, so that a negative count stays an error


class RetryConfig(ConstructConfig):
    attempts: Annotated[int, Field(ge=1, le=10_000)] | Forever = Field(
        description="tries in total, the first included; forever: until it succeeds"
    )


class TimeoutConfig(ConstructConfig):
    seconds: float = Field(gt=0.0, le=86_400.0, description="tree/robot time allowed")


class RepeatConfig(ConstructConfig):
    times: Annotated[int, Field(ge=1, le=10_000_000)] | Forever = Field(
        description="successes needed; forever: until it fails"
    )


class SwitchConfig(ConstructConfig):
    variable: str = Field(pattern=KEY_PATTERN, description="blackboard key that picks the child")
    cases: list[Value] = Field(
        min_length=1, max_length=100, description="a value per child; the last child is the default"
    )

    @field_validator("cases")
    @classmethod
    def _distinct(cls, cases: list[Value]) -> list[Value]:
        for i, case in enumerate(cases):
            if any(matches(case, earlier) for earlier in cases[:i]):
                raise ValueError(f"case {case!r} is given twice (a case matches once)")
        return cases

    def reads(self) -> list[tuple[str, str]]:
        return [("variable", self.variable)]

    def child_problems(self, children: int) -> list[tuple[str, str]]:
        """One child per case and the default: len(cases) + 1 children."""
        n = len(self.cases)
        if children == n + 1:
            return []
        wanted = f"{n} cases take {n + 1} children (one per case, the default last)"
        return [("cases", f"{wanted}, found {children}")]


class TryCatchConfig(ConstructConfig):
    catch_on_halt: bool = Field(
        default=False, description="a halt during the try block ticks the catch once"
    )


class RunOnceConfig(ConstructConfig):
    then: Literal["success", "failure", "same"] = Field(
        default="success",
        description="what it returns after the child's run: success or failure (BT.CPP's "
        "SKIPPED), or same: the child's result",
    )


class DelayConfig(ConstructConfig):
    seconds: float = Field(ge=0.0, le=86_400.0, description="tree time before the child starts")


class PreconditionConfig(ConstructConfig):
    when: ConditionText
    otherwise: Literal["failure", "success"] = Field(
        default="failure", description="returned without ticking the child when `when` is false"
    )

    def reads(self) -> list[tuple[str, str]]:
        return [("when", key) for key in parse_condition(self.when).reads()]


class SubtreeConfig(ConstructConfig):
    file: str = Field(min_length=1, description="tree file, relative to this file")
    params: dict[str, JsonValue] = Field(default_factory=dict, description="subtree params")


STATUS = {"success": Status.SUCCESS, "failure": Status.FAILURE}


def threshold(value: str | int, n: int) -> int:
    """A parallel threshold as a count of children."""
    if isinstance(value, int):
        return value
    return n if value == "all" else 1


def _parallel(synchronise: bool) -> Builder:
    def build(name: str, cfg: ParallelConfig, kids: list[Behaviour], _ctx: RunContext) -> Behaviour:
        n = len(kids)
        success, failure = threshold(cfg.success, n), threshold(cfg.failure, n)
        return Parallel(name, kids, success, failure, synchronise, cfg.decide)

    return build


def _parallel_all(
    name: str, cfg: ParallelAllConfig, kids: list[Behaviour], _ctx: RunContext
) -> Behaviour:
    return ParallelAll(name, kids, threshold(cfg.failure, len(kids)))


_PARALLEL = ports.concurrent(lambda c, n: threshold(c.success, n) == n)
_PARALLEL_ALL = ports.concurrent(lambda c, n: threshold(c.failure, n) == 1, all_finish=True)
_PRECONDITION = ports.unless(lambda c: c.otherwise == "success")

CONSTRUCTS: tuple[Construct, ...] = (
    Construct(
        "sequence",
        CHILDREN,
        NoConfig,
        "Children in order until one fails; resumes at the RUNNING child, restarts "
        "from the first after a failure or halt (BT.CPP's Sequence).",
        lambda n, _c, k, _x: py_trees.composites.Sequence(n, memory=True, children=k),
        flow=ports.sequence,
    ),
    Construct(
        "sequence_with_memory",
        CHILDREN,
        NoConfig,
        "Children in order until one fails; after a failure or halt resumes at that "
        "child (BT.CPP's SequenceWithMemory).",
        lambda n, _c, k, _x: SequenceWithMemory(n, k),
        flow=ports.sequence,
    ),
    Construct(
        "reactive_sequence",
        CHILDREN,
        NoConfig,
        "Children in order, re-checked from the first on every tick (no memory).",
        lambda n, _c, k, _x: py_trees.composites.Sequence(n, memory=False, children=k),
        flow=ports.sequence,
    ),
    Construct(
        "fallback",
        CHILDREN,
        NoConfig,
        "Children in order until one succeeds; resumes at the RUNNING child (memory).",
        lambda n, _c, k, _x: py_trees.composites.Selector(n, memory=True, children=k),
        flow=ports.fallback,
    ),
    Construct(
        "reactive_fallback",
        CHILDREN,
        NoConfig,
        "Higher-priority children re-tried every tick; a success halts the running one.",
        lambda n, _c, k, _x: py_trees.composites.Selector(n, memory=False, children=k),
        flow=ports.fallback,
    ),
    Construct(
        "parallel",
        CHILDREN,
        ParallelConfig,
        "Unfinished children in order every tick; finishes at the child that meets a "
        "threshold (BT.CPP's Parallel).",
        _parallel(synchronise=True),
        flow=_PARALLEL,
    ),
    Construct(
        "parallel_all",
        CHILDREN,
        ParallelAllConfig,
        "Unfinished children every tick until all finished; fails if `failure` of them "
        "failed (BT.CPP's ParallelAll).",
        _parallel_all,
        flow=_PARALLEL_ALL,
    ),
    Construct(
        "reactive_parallel",
        CHILDREN,
        ParallelConfig,
        "All children every tick, finished ones restarted, until a threshold is met.",
        _parallel(synchronise=False),
        flow=_PARALLEL,
    ),
    Construct(
        "if_then_else",
        (Children(least=2, most=3),),
        NoConfig,
        "The first child until it finishes; then the second if it succeeded, else the "
        "third (BT.CPP's IfThenElse).",
        lambda n, _c, k, _x: IfThenElse(n, k),
        flow=ports.branches,
    ),
    Construct(
        "while_do_else",
        (Children(least=2, most=3),),
        NoConfig,
        "The first child every tick; the second while it succeeds, else the third, halting "
        "the other (BT.CPP's WhileDoElse).",
        lambda n, _c, k, _x: WhileDoElse(n, k),
        flow=ports.branches,
    ),
    Construct(
        "switch",
        (Children(least=2),),
        SwitchConfig,
        "The child of the case the blackboard `variable` equals, else the last (BT.CPP's Switch).",
        lambda n, c, k, _x: Switch(n, k, c.variable, c.cases),
        flow=ports.alternatives,
    ),
    Construct(
        "try_catch",
        (Children(least=2),),
        TryCatchConfig,
        "All but the last child as a sequence; if one fails, the last (the catch), then "
        "FAILURE (BT.CPP's TryCatch).",
        lambda n, c, k, _x: TryCatch(n, k, c.catch_on_halt),
        flow=ports.try_catch,
    ),
    Construct(
        "async_sequence",
        CHILDREN,
        NoConfig,
        "A sequence that gives every child a tick of its own to start in (BT.CPP's AsyncSequence).",
        lambda n, _c, k, _x: AsyncSequence(n, k),
        flow=ports.sequence,
    ),
    Construct(
        "retry",
        ONE_CHILD,
        RetryConfig,
        "Re-run the child after a failure, up to `attempts` tries in total, one tick each.",
        lambda n, c, k, _x: (
            RetryForever(n, k[0])
            if c.attempts == "forever"
            else py_trees.decorators.Retry(n, k[0], num_failures=c.attempts)
        ),
        flow=ports.passes,
    ),
    Construct(
        "timeout",
        ONE_CHILD,
        TimeoutConfig,
        "Halt the child and fail when `seconds` of tree time pass, even while RUNNING.",
        lambda n, c, k, x: Timeout(n, k[0], c.seconds, x),
        flow=ports.may_cut,
    ),
    Construct(
        "repeat",
        ONE_CHILD,
        RepeatConfig,
        "Run the child again after each success until it succeeded `times` times.",
        lambda n, c, k, _x: py_trees.decorators.Repeat(
            n, k[0], num_success=-1 if c.times == "forever" else c.times
        ),
        flow=ports.passes,
    ),
    Construct(
        "inverter",
        ONE_CHILD,
        NoConfig,
        "Swap the child's SUCCESS and FAILURE.",
        lambda n, _c, k, _x: py_trees.decorators.Inverter(n, k[0]),
        flow=ports.swaps,
    ),
    Construct(
        "force_success",
        ONE_CHILD,
        NoConfig,
        "SUCCESS when the child finishes, whatever it returned (BT.CPP's ForceSuccess).",
        lambda n, _c, k, _x: py_trees.decorators.FailureIsSuccess(n, k[0]),
        flow=ports.ends_either,
    ),
    Construct(
        "force_failure",
        ONE_CHILD,
        NoConfig,
        "FAILURE when the child finishes, whatever it returned (BT.CPP's ForceFailure).",
        lambda n, _c, k, _x: py_trees.decorators.SuccessIsFailure(n, k[0]),
        flow=ports.ends_either,
    ),
    Construct(
        "keep_running_until_failure",
        ONE_CHILD,
        NoConfig,
        "RUNNING while the child succeeds, restarting it; FAILURE when it fails.",
        lambda n, _c, k, _x: py_trees.decorators.SuccessIsRunning(n, k[0]),
        flow=ports.ends_either,
    ),
    Construct(
        "run_once",
        ONE_CHILD,
        RunOnceConfig,
        "Tick the child until it finishes once; afterwards return `then` without it.",
        lambda n, c, k, _x: RunOnce(n, k[0], STATUS.get(c.then)),
        flow=ports.ends_either,
    ),
    Construct(
        "delay",
        ONE_CHILD,
        DelayConfig,
        "RUNNING for `seconds` of tree time, then tick the child (BT.CPP's Delay).",
        lambda n, c, k, x: Delay(n, k[0], c.seconds, x),
        flow=ports.passes,
    ),
    Construct(
        "precondition",
        ONE_CHILD,
        PreconditionConfig,
        "Before the child starts, check `when`; false returns `otherwise` (BT.CPP's "
        "Precondition, _skipIf).",
        lambda n, c, k, _x: Precondition(
            n, k[0], parse_condition(c.when), c.when, STATUS[c.otherwise]
        ),
        flow=_PRECONDITION,
    ),
    Construct(
        "guard",
        (Child("condition", leaf=True), Child()),
        NoConfig,
        "Tick the condition leaf every tick; the tick it fails, halt the child and fail.",
        lambda n, _c, k, _x: Guard(n, k[0], k[1]),
        flow=ports.guarded,
    ),
    Construct(
        "record",
        ONE_CHILD,
        NoConfig,
        "Record the child's exploration episode into the collection's dataset when it ends.",
        lambda n, _c, k, x: Record(n, k[0], x),
        flow=ports.passes,
    ),
    Construct(
        "subtree",
        (),
        SubtreeConfig,
        "Include another tree file with parameters.",
        lambda n, c, k, _x: Subtree(n, k[0], c.file),
        include=True,
        flow=ports.passes,
    ),
)
