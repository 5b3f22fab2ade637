"""Decorators the tree language needs beyond py_trees': tree-time timeout, guard, subtree.

py_trees' own `Timeout` reads the wall clock and lets the child run one more tick after the
deadline; `EternalGuard` takes a Python callable. These work on the run context's clock and
on a condition leaf written in the tree, and halt the RUNNING child through the normal
`stop(INVALID)` path, so the child's `Leaf.halt()` runs exactly once.
"""

from __future__ import annotations

from collections.abc import Iterator

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import BlackBoxLevel, Status

from behaviours.context import RunContext

EPS = 1e-9  # tick times are n / rate: compare with a tolerance


class _Preempting(py_trees.decorators.Decorator):
    """A decorator whose `tick` decides first whether the child runs at all."""

    def tick_child(self) -> Iterator[Behaviour]:
        """Tick the child and take its status, stopping this node when the child finished."""
        yield from self.decorated.tick()
        status = self.decorated.status
        if status != Status.RUNNING:
            self.stop(status)
        self.status = status
        yield self

    def update(self) -> Status:
        """Abstract in py_trees; unused, since `tick` decides."""
        return self.decorated.status


class Timeout(_Preempting):
    """FAILURE once `seconds` of tree time have passed since the child started.

    The deadline is checked before the child is ticked, so a child that is still RUNNING at
    the deadline is halted without being ticked again; it fires whether or not the child
    ever returns.
    """

    def __init__(self, name: str, child: Behaviour, seconds: float, context: RunContext):
        super().__init__(name=name, child=child)
        self.seconds = seconds
        self.context = context
        self.deadline = 0.0

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.deadline = self.context.now() + self.seconds
            self.feedback_message = ""
            self.initialise()
        elif self.context.now() >= self.deadline - EPS:
            self.feedback_message = f"timed out after {self.seconds:g} s"
            self.stop(Status.FAILURE)  # Decorator.stop halts the RUNNING child
            yield self
            return
        yield from self.tick_child()


class Guard(_Preempting):
    """Tick `condition` every tick before the child; the tick it is not SUCCESS, halt the
    child and fail.

    The condition is a leaf that decides within one tick; a RUNNING condition counts as not
    satisfied. It is kept as the first of `children` so renderers and paths show it.
    """

    def __init__(self, name: str, condition: Behaviour, child: Behaviour):
        super().__init__(name=name, child=child)
        self.condition = condition
        condition.parent = self
        self.children.insert(0, condition)

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.initialise()
        yield from self.condition.tick()
        if self.condition.status != Status.SUCCESS:
            if self.condition.status == Status.RUNNING:
                self.condition.stop(Status.INVALID)
                self.feedback_message = f"condition '{self.condition.name}' did not decide"
            else:
                self.feedback_message = f"condition '{self.condition.name}' is false"
            self.stop(Status.FAILURE)
            yield self
            return
        self.feedback_message = ""
        yield from self.tick_child()

    def stop(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.condition.status != Status.INVALID:
            self.condition.stop(Status.INVALID)
        super().stop(new_status)


class Subtree(py_trees.decorators.PassThrough):
    """The boundary of an included tree file: passes its child's status through.

    It exists so that paths, renderings and statistics show where an include starts.
    """

    def __init__(self, name: str, child: Behaviour, file: str):
        super().__init__(name=name, child=child)
        self.file = file
        self.blackbox_level = BlackBoxLevel.COMPONENT
