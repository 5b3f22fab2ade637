"""Parallels with BehaviorTree.CPP 4's semantics: `Parallel` (its Parallel) and `ParallelAll`.

`Parallel` finishes on thresholds: SUCCESS once `success` children succeeded, FAILURE once
`failure` children failed or success became unreachable. As in BT.CPP, the thresholds are
checked after each child in order (`decide="each_child"`): the parallel returns at once, and
the children after that one are not ticked in that tick. `decide="after_all"` ticks every
unfinished child first and then checks success before failure (Crux's earlier order, kept for
trees that count a same-tick success over a failure). With `synchronise` (the `parallel`
node, as BT.CPP) a child that finished keeps its result until the parallel finishes; without
it (`reactive_parallel`, no BT.CPP counterpart) every child is ticked on every tick and only
this tick's results count. When a parallel finishes, RUNNING children are halted.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Literal

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import ParallelPolicy, Status

Decide = Literal["each_child", "after_all"]
DONE = (Status.SUCCESS, Status.FAILURE)


class Thresholds(ParallelPolicy.Base):
    """Policy object (py_trees shows its class name on the rendered node)."""

    def __init__(self, success: int, failure: int, synchronise: bool, decide: Decide):
        super().__init__(synchronise=synchronise)
        self.success = success
        self.failure = failure
        self.decide = decide


class _Counted(py_trees.composites.Parallel):
    """A py_trees Parallel that decides by itself in `tick`."""

    def validate_policy_configuration(self) -> None:
        """Thresholds are checked at construction; nothing to verify per tick."""

    def restart(self) -> None:
        """A fresh start: children from the previous run are reset (never halted: none is
        RUNNING once the parallel finished)."""
        for child in self.children:
            if child.status != Status.INVALID:
                child.stop(Status.INVALID)
        self.current_child = None
        self.initialise()

    def finish(self, status: Status, successes: int, failures: int) -> Iterator[Behaviour]:
        self.feedback_message = f"{successes} succeeded, {failures} failed of {len(self.children)}"
        if status != Status.RUNNING:
            self.stop(status)  # halts children still RUNNING
        self.status = status
        yield self


class Parallel(_Counted):
    """Tick the children in order each tick; finish on the success or failure threshold.

    FAILURE when `failure` children failed, or when fewer than `success` can still succeed.
    """

    def __init__(
        self,
        name: str,
        children: Sequence[Behaviour],
        success: int,
        failure: int,
        synchronise: bool,
        decide: Decide = "each_child",
    ):
        if not 1 <= success <= len(children) or not 1 <= failure <= len(children):
            raise ValueError(f"thresholds must lie in 1..{len(children)} children")
        policy = Thresholds(success, failure, synchronise, decide)
        super().__init__(name, policy, children)
        self.thresholds = policy

    def outcome(self, successes: int, failures: int) -> Status:
        t = self.thresholds
        if successes >= t.success:
            return Status.SUCCESS
        if failures >= t.failure or len(self.children) - failures < t.success:
            return Status.FAILURE
        return Status.RUNNING

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.restart()
        sync = self.thresholds.synchronise
        each = self.thresholds.decide == "each_child"
        kept = [c.status for c in self.children if sync and c.status in DONE]
        successes, failures = kept.count(Status.SUCCESS), kept.count(Status.FAILURE)
        status = Status.RUNNING
        for child in self.children:
            if sync and child.status in DONE:
                continue
            self.current_child = child
            yield from child.tick()
            successes += child.status == Status.SUCCESS
            failures += child.status == Status.FAILURE
            if each:
                status = self.outcome(successes, failures)
                if status != Status.RUNNING:
                    break
        if not each:
            status = self.outcome(successes, failures)
        yield from self.finish(status, successes, failures)


class ParallelAll(_Counted):
    """BT.CPP's ParallelAll: tick every unfinished child each tick until all have finished;
    then FAILURE if at least `failure` of them failed, SUCCESS otherwise."""

    def __init__(self, name: str, children: Sequence[Behaviour], failure: int):
        if not 1 <= failure <= len(children):
            raise ValueError(f"the failure threshold must lie in 1..{len(children)} children")
        super().__init__(name, Thresholds(len(children), failure, True, "after_all"), children)
        self.failure = failure

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.restart()
        for child in self.children:
            if child.status not in DONE:
                self.current_child = child
                yield from child.tick()
        statuses = [c.status for c in self.children]
        successes, failures = statuses.count(Status.SUCCESS), statuses.count(Status.FAILURE)
        status = Status.RUNNING
        if successes + failures == len(self.children):
            status = Status.FAILURE if failures >= self.failure else Status.SUCCESS
        yield from self.finish(status, successes, failures)
