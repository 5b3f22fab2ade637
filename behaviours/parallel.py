"""A parallel with success and failure thresholds (BehaviorTree.CPP's semantics).

py_trees' Parallel fails as soon as one child fails and knows only all/one/selected success
policies. Here `success` children must succeed for SUCCESS and `failure` children must fail
for FAILURE (or success must have become unreachable). With `synchronise` (the `parallel`
node) a child that finished keeps its result until the parallel finishes; without it (the
`reactive_parallel` node) every child is ticked on every tick, finished or not. When the
parallel finishes, RUNNING children are halted.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import ParallelPolicy, Status


class Thresholds(ParallelPolicy.Base):
    """Policy object (py_trees shows its class name on the rendered node)."""

    def __init__(self, success: int, failure: int, synchronise: bool):
        super().__init__(synchronise=synchronise)
        self.success = success
        self.failure = failure


class Parallel(py_trees.composites.Parallel):
    """Tick all children each tick; finish on the success or failure threshold."""

    def __init__(
        self,
        name: str,
        children: Sequence[Behaviour],
        success: int,
        failure: int,
        synchronise: bool,
    ):
        if not 1 <= success <= len(children) or not 1 <= failure <= len(children):
            raise ValueError(f"thresholds must lie in 1..{len(children)} children")
        policy = Thresholds(success, failure, synchronise)
        super().__init__(name, policy, children)
        self.thresholds = policy

    def validate_policy_configuration(self) -> None:
        """Thresholds are checked at construction; nothing to verify per tick."""

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            for child in self.children:
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self.current_child = None
            self.initialise()
        sync = self.thresholds.synchronise
        for child in self.children:
            if sync and child.status in (Status.SUCCESS, Status.FAILURE):
                continue
            yield from child.tick()
        successes = sum(c.status == Status.SUCCESS for c in self.children)
        failures = sum(c.status == Status.FAILURE for c in self.children)
        n = len(self.children)
        if successes >= self.thresholds.success:
            new_status = Status.SUCCESS
        elif failures >= self.thresholds.failure or n - failures < self.thresholds.success:
            new_status = Status.FAILURE
        else:
            new_status = Status.RUNNING
        self.feedback_message = f"{successes} succeeded, {failures} failed of {n}"
        self.current_child = self.children[-1]
        if new_status != Status.RUNNING:
            self.stop(new_status)  # halts children still RUNNING
        self.status = new_status
        yield self
