"""BehaviorTree.CPP's SequenceWithMemory, which py_trees' memory sequence is not.

py_trees' `Sequence(memory=True)` (Crux's `sequence`) is BT.CPP's Sequence: it resumes at
the RUNNING child, and after a FAILURE or a halt it starts again from the first child.
BT.CPP's SequenceWithMemory (`sequence_with_memory`) keeps its place across both: the tick
after a FAILURE, or after being halted, resumes at the child that failed or was halted, and
the children before it are not ticked again. Only SUCCESS (every child succeeded) starts it
over.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status


class SequenceWithMemory(py_trees.composites.Sequence):
    """Children in order; FAILURE at the first failing child, SUCCESS when all succeeded.

    After a FAILURE or a halt it resumes at that child, never re-ticking the ones that
    succeeded before it (BT.CPP's SequenceWithMemory).
    """

    def __init__(self, name: str, children: Sequence[Behaviour]):
        super().__init__(name, memory=True, children=list(children))
        self.resume = 0  # index of the child the next tick starts at

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            for child in self.children:
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self.initialise()
        for child in self.children[self.resume :]:
            self.current_child = child
            yield from child.tick()
            if child.status != Status.SUCCESS:
                if child.status == Status.RUNNING:
                    self.status = Status.RUNNING
                else:
                    self.stop(child.status)
                yield self
                return
            self.resume += 1
        self.resume = 0
        self.stop(Status.SUCCESS)
        yield self
