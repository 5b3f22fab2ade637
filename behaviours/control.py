"""BehaviorTree.CPP 4's control nodes that py_trees lacks: IfThenElse, WhileDoElse, Switch,
TryCatch and AsyncSequence, each ticking as BT.CPP's (src/controls/*.cpp).

BT.CPP resets a control node's children when it finishes; py_trees keeps finished children's
statuses for introspection until the node starts again. These follow py_trees: children
still RUNNING are halted when the node finishes (`Leaf.halt` runs once), the others are reset
at the next fresh start. No SKIPPED status: py_trees has none (docs/trees.md says how Crux
spells a skip).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from behaviours.conditions import Value

DONE = (Status.SUCCESS, Status.FAILURE)


class _Control(py_trees.composites.Composite):
    """A composite that decides by itself in `tick`, with py_trees' stop and reset rules."""

    def __init__(self, name: str, children: Sequence[Behaviour]):
        super().__init__(name, list(children))

    def restart(self) -> None:
        """A fresh start: reset the children left from the previous run."""
        for child in self.children:
            if child.status != Status.INVALID:
                child.stop(Status.INVALID)
        self.current_child = None
        self.initialise()

    def halt_child(self, child: Behaviour) -> None:
        if child.status == Status.RUNNING:
            child.stop(Status.INVALID)

    def run(self, child: Behaviour) -> Iterator[Behaviour]:
        self.current_child = child
        yield from child.tick()

    def finish(self, status: Status) -> Iterator[Behaviour]:
        """RUNNING stays; SUCCESS or FAILURE halts the children still RUNNING."""
        if status != Status.RUNNING:
            for child in self.children:
                self.halt_child(child)
            self.stop(status)
        self.status = status
        yield self


class IfThenElse(_Control):
    """BT.CPP's IfThenElse: tick the condition (first child) until it finishes, then the
    second child if it succeeded, else the third (FAILURE without one); the chosen branch
    runs to its end without the condition being ticked again."""

    def __init__(self, name: str, children: Sequence[Behaviour]):
        if len(children) not in (2, 3):
            raise ValueError(f"takes 2 or 3 children (condition, then, else), got {len(children)}")
        super().__init__(name, children)
        self.branch = 0  # 0: the condition has not decided yet

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.restart()
            self.branch = 0
        if self.branch == 0:
            condition = self.children[0]
            yield from self.run(condition)
            if condition.status == Status.RUNNING:
                yield from self.finish(Status.RUNNING)
                return
            if condition.status == Status.SUCCESS:
                self.branch = 1
            elif len(self.children) == 3:
                self.branch = 2
            else:
                yield from self.finish(Status.FAILURE)
                return
        chosen = self.children[self.branch]
        yield from self.run(chosen)
        yield from self.finish(chosen.status)


class WhileDoElse(_Control):
    """BT.CPP's WhileDoElse: the condition is ticked on every tick; SUCCESS ticks the second
    child (halting the third), FAILURE the third (halting the second; FAILURE without one).
    A RUNNING condition returns RUNNING without ticking a branch."""

    def __init__(self, name: str, children: Sequence[Behaviour]):
        if len(children) not in (2, 3):
            raise ValueError(f"takes 2 or 3 children (condition, do, else), got {len(children)}")
        super().__init__(name, children)

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.restart()
        condition, do = self.children[0], self.children[1]
        otherwise = self.children[2] if len(self.children) == 3 else None
        yield from self.run(condition)
        if condition.status == Status.RUNNING:
            yield from self.finish(Status.RUNNING)
            return
        if condition.status == Status.SUCCESS:
            if otherwise is not None:
                self.halt_child(otherwise)
            chosen: Behaviour | None = do
        else:
            self.halt_child(do)
            chosen = otherwise
        if chosen is None:
            yield from self.finish(Status.FAILURE)
            return
        yield from self.run(chosen)
        yield from self.finish(chosen.status)


def matches(value: object, case: Value) -> bool:
    """A Switch case matches a value of the same kind: number with number (1 == 1.0),
    string with string, boolean with boolean. BT.CPP compares their text instead."""
    if isinstance(value, bool) or isinstance(case, bool):
        return isinstance(value, bool) and isinstance(case, bool) and value == case
    if isinstance(value, int | float) and isinstance(case, int | float):
        return value == case
    return isinstance(value, str) and isinstance(case, str) and value == case


class Switch(_Control):
    """BT.CPP's SwitchN: each tick, read the blackboard `variable` and tick the child of the
    first matching case, the last child (the default) when none matches or the key is not
    set; a child RUNNING from an earlier tick is halted when another case matches."""

    def __init__(
        self,
        name: str,
        children: Sequence[Behaviour],
        variable: str,
        cases: Sequence[Value],
    ):
        if len(children) != len(cases) + 1:
            raise ValueError(
                f"takes one child per case and a default: {len(cases) + 1} children "
                f"for {len(cases)} cases, got {len(children)}"
            )
        super().__init__(name, children)
        self.variable = variable
        self.cases = tuple(cases)
        self.board = self.attach_blackboard_client(name=name)
        self.board.register_key(variable, access=py_trees.common.Access.READ)

    def choice(self) -> int:
        try:
            value = self.board.get(self.variable)
        except KeyError:
            return len(self.cases)
        for i, case in enumerate(self.cases):
            if matches(value, case):
                return i
        return len(self.cases)

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.restart()
        chosen = self.children[self.choice()]
        for child in self.children:
            if child is not chosen:
                self.halt_child(child)
        self.feedback_message = f"{self.variable} -> {chosen.name}"
        yield from self.run(chosen)
        yield from self.finish(chosen.status)


class TryCatch(_Control):
    """BT.CPP's TryCatch: all children but the last run as a sequence (the try block); the
    tick one fails, the try block is halted and the last child (the catch) runs, in the same
    tick; when the catch finishes, whatever its result, the node fails. SUCCESS when the try
    block succeeds. With `catch_on_halt`, a halt during the try block ticks the catch once
    (halted if it is still RUNNING) before the node stops."""

    def __init__(self, name: str, children: Sequence[Behaviour], catch_on_halt: bool):
        if len(children) < 2:
            raise ValueError(f"takes at least 2 children (try..., catch), got {len(children)}")
        super().__init__(name, children)
        self.catch_on_halt = catch_on_halt
        self.index = 0  # the try child the next tick resumes at
        self.catching = False

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.restart()
            self.index, self.catching = 0, False
        tries, catch = self.children[:-1], self.children[-1]
        while not self.catching and self.index < len(tries):
            child = tries[self.index]
            yield from self.run(child)
            if child.status == Status.RUNNING:
                yield from self.finish(Status.RUNNING)
                return
            if child.status == Status.FAILURE:
                for done in tries:
                    self.halt_child(done)
                self.catching = True
                break
            self.index += 1
        if not self.catching:
            yield from self.finish(Status.SUCCESS)
            return
        yield from self.run(catch)
        if catch.status == Status.RUNNING:
            yield from self.finish(Status.RUNNING)
            return
        self.feedback_message = f"caught: the catch '{catch.name}' ended {catch.status.value}"
        yield from self.finish(Status.FAILURE)

    def stop(self, new_status: Status = Status.INVALID) -> None:
        if (
            new_status == Status.INVALID
            and self.status == Status.RUNNING
            and self.catch_on_halt
            and not self.catching
        ):
            for child in self.children[:-1]:
                self.halt_child(child)
            catch = self.children[-1]
            for _ in catch.tick():  # the clean-up, once, inside the halt
                pass
            self.halt_child(catch)
        super().stop(new_status)


class AsyncSequence(_Control):
    """BT.CPP's AsyncSequence: a `sequence` that returns RUNNING after each child that
    started and succeeded within one tick, so every child starts in a tick of its own and a
    reactive parent can preempt between them."""

    def __init__(self, name: str, children: Sequence[Behaviour]):
        super().__init__(name, children)
        self.index = 0

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            self.restart()
            self.index = 0
        while self.index < len(self.children):
            child = self.children[self.index]
            resumed = child.status == Status.RUNNING
            yield from self.run(child)
            if child.status != Status.SUCCESS:
                yield from self.finish(child.status)
                return
            self.index += 1
            if not resumed and self.index < len(self.children):
                yield from self.finish(Status.RUNNING)
                return
        yield from self.finish(Status.SUCCESS)
