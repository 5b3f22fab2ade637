"""Decorators the tree language needs beyond py_trees': tree-time timeout and delay, guard,
precondition, run-once, endless retry, subtree.

py_trees' own `Timeout` reads the wall clock and lets the child run one more tick after the
deadline; `EternalGuard` takes a Python callable. These work on the run context's clock and
on a condition leaf or expression written in the tree, and halt the RUNNING child through the
normal `stop(INVALID)` path, so the child's `Leaf.halt()` runs exactly once.
"""

from __future__ import annotations

from collections.abc import Iterator

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import BlackBoxLevel, Status

from behaviours.conditions import EvalError, Node, holds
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


class Delay(_Preempting):
    """BT.CPP's Delay: RUNNING for `seconds` of tree time, then tick the child until it
    finishes; the child's first tick is the first tick at or after the delay."""

    def __init__(self, name: str, child: Behaviour, seconds: float, context: RunContext):
        super().__init__(name=name, child=child)
        self.seconds = seconds
        self.context = context
        self.until = 0.0

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.until = self.context.now() + self.seconds
            self.initialise()
        left = self.until - self.context.now()
        if left > EPS and self.decorated.status != Status.RUNNING:
            self.feedback_message = f"{left:.2f} s of delay left"
            self.status = Status.RUNNING
            yield self
            return
        self.feedback_message = ""
        yield from self.tick_child()


class RunOnce(_Preempting):
    """BT.CPP's RunOnce: tick the child until it finishes once; after that it is never
    ticked again and this node returns `then` at once: the child's result (`same`, BT.CPP's
    then_skip=false) or a fixed status standing for BT.CPP's SKIPPED (`success`, the
    default: a sequence goes on past it; `failure`: a fallback does)."""

    def __init__(self, name: str, child: Behaviour, then: Status | None):
        super().__init__(name=name, child=child)
        self.then = then  # None: the child's result
        self.outcome: Status | None = None

    def tick(self) -> Iterator[Behaviour]:
        if self.outcome is not None:
            status = self.outcome if self.then is None else self.then
            done = self.outcome.value.lower()
            self.feedback_message = (
                f"skipped: ran once ({done})" if self.then else f"ran once: {done}"
            )
            self.stop(status)
            yield self
            return
        if self.status != Status.RUNNING:
            self.initialise()
        yield from self.decorated.tick()
        status = self.decorated.status
        if status != Status.RUNNING:
            self.outcome = status
            self.stop(status)
        self.status = status
        yield self


class RetryForever(py_trees.decorators.Retry):
    """`retry` with `attempts: forever` (BT.CPP's num_attempts=-1): every failure starts
    another attempt, one tick later; only a success ends it (or a halt)."""

    def __init__(self, name: str, child: Behaviour):
        super().__init__(name=name, child=child, num_failures=0)

    def update(self) -> Status:
        if self.decorated.status == Status.FAILURE:
            self.failures += 1
            self.feedback_message = f"attempt {self.failures} failed, retrying"
            return Status.RUNNING
        self.feedback_message = f"{self.failures} attempts failed before"
        return self.decorated.status


class Precondition(_Preempting):
    """BT.CPP's Precondition (and its _skipIf / _failureIf / _successIf attributes): before
    the child starts, evaluate `condition` on the blackboard; false returns `otherwise` at
    once without ticking the child, true runs the child to its end without re-checking.
    A condition that cannot be evaluated (a key not set, a value of the wrong type) fails."""

    def __init__(self, name: str, child: Behaviour, condition: Node, text: str, otherwise: Status):
        super().__init__(name=name, child=child)
        self.condition = condition
        self.text = text
        self.otherwise = otherwise
        self.board = self.attach_blackboard_client(name=name)
        for key in condition.reads():
            self.board.register_key(key, access=py_trees.common.Access.READ)

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.initialise()
            try:
                ok = holds(self.condition, self.board.get)
            except EvalError as err:
                self.feedback_message = f"'{self.text}': {err}"
                self.stop(Status.FAILURE)
                yield self
                return
            if not ok:
                self.feedback_message = f"skipped: '{self.text}' is false"
                self.stop(self.otherwise)
                yield self
                return
        self.feedback_message = ""
        yield from self.tick_child()
