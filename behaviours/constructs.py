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

from typing import Literal

import py_trees
from py_trees.behaviour import Behaviour
from pydantic import Field, JsonValue

from behaviours.collection import Record
from behaviours.context import RunContext
from behaviours.decorators import Guard, Subtree, Timeout
from behaviours.parallel import Decide, Parallel, ParallelAll
from behaviours.registry import Builder, Child, Children, Construct, ConstructConfig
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


class RetryConfig(ConstructConfig):
    attempts: int = Field(ge=1, le=10_000, description="tries in total, the first included")


class TimeoutConfig(ConstructConfig):
    seconds: float = Field(gt=0.0, le=86_400.0, description="tree/robot time allowed")


class RepeatConfig(ConstructConfig):
    times: int = Field(ge=1, le=10_000_000, description="successes needed")


class SubtreeConfig(ConstructConfig):
    file: str = Field(min_length=1, description="tree file, relative to this file")
    params: dict[str, JsonValue] = Field(default_factory=dict, description="subtree params")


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


CONSTRUCTS: tuple[Construct, ...] = (
    Construct(
        "sequence",
        CHILDREN,
        NoConfig,
        "Children in order until one fails; resumes at the RUNNING child, restarts "
        "from the first after a failure or halt (BT.CPP's Sequence).",
        lambda n, _c, k, _x: py_trees.composites.Sequence(n, memory=True, children=k),
    ),
    Construct(
        "sequence_with_memory",
        CHILDREN,
        NoConfig,
        "Children in order until one fails; after a failure or halt resumes at that "
        "child (BT.CPP's SequenceWithMemory).",
        lambda n, _c, k, _x: SequenceWithMemory(n, k),
    ),
    Construct(
        "reactive_sequence",
        CHILDREN,
        NoConfig,
        "Children in order, re-checked from the first on every tick (no memory).",
        lambda n, _c, k, _x: py_trees.composites.Sequence(n, memory=False, children=k),
    ),
    Construct(
        "fallback",
        CHILDREN,
        NoConfig,
        "Children in order until one succeeds; resumes at the RUNNING child (memory).",
        lambda n, _c, k, _x: py_trees.composites.Selector(n, memory=True, children=k),
    ),
    Construct(
        "reactive_fallback",
        CHILDREN,
        NoConfig,
        "Higher-priority children re-tried every tick; a success halts the running one.",
        lambda n, _c, k, _x: py_trees.composites.Selector(n, memory=False, children=k),
    ),
    Construct(
        "parallel",
        CHILDREN,
        ParallelConfig,
        "Unfinished children in order every tick; finishes at the child that meets a "
        "threshold (BT.CPP's Parallel).",
        _parallel(synchronise=True),
    ),
    Construct(
        "parallel_all",
        CHILDREN,
        ParallelAllConfig,
        "Unfinished children every tick until all finished; fails if `failure` of them "
        "failed (BT.CPP's ParallelAll).",
        _parallel_all,
    ),
    Construct(
        "reactive_parallel",
        CHILDREN,
        ParallelConfig,
        "All children every tick, finished ones restarted, until a threshold is met.",
        _parallel(synchronise=False),
    ),
    Construct(
        "retry",
        ONE_CHILD,
        RetryConfig,
        "Re-run the child after a failure, up to `attempts` tries in total.",
        lambda n, c, k, _x: py_trees.decorators.Retry(n, k[0], num_failures=c.attempts),
    ),
    Construct(
        "timeout",
        ONE_CHILD,
        TimeoutConfig,
        "Halt the child and fail when `seconds` of tree time pass, even while RUNNING.",
        lambda n, c, k, x: Timeout(n, k[0], c.seconds, x),
    ),
    Construct(
        "repeat",
        ONE_CHILD,
        RepeatConfig,
        "Run the child again after each success until it succeeded `times` times.",
        lambda n, c, k, _x: py_trees.decorators.Repeat(n, k[0], num_success=c.times),
    ),
    Construct(
        "inverter",
        ONE_CHILD,
        NoConfig,
        "Swap the child's SUCCESS and FAILURE.",
        lambda n, _c, k, _x: py_trees.decorators.Inverter(n, k[0]),
    ),
    Construct(
        "guard",
        (Child("condition", leaf=True), Child()),
        NoConfig,
        "Tick the condition leaf every tick; the tick it fails, halt the child and fail.",
        lambda n, _c, k, _x: Guard(n, k[0], k[1]),
    ),
    Construct(
        "record",
        ONE_CHILD,
        NoConfig,
        "Record the child's exploration episode into the collection's dataset when it ends.",
        lambda n, _c, k, x: Record(n, k[0], x),
    ),
    Construct(
        "subtree",
        (),
        SubtreeConfig,
        "Include another tree file with parameters.",
        lambda n, c, k, _x: Subtree(n, k[0], c.file),
        include=True,
    ),
)
