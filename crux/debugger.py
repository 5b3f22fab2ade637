"""Breakpoints and stepping for `crux run --live --break PATH`: the tree pauses before a
listed node ticks, and the viewer's page steps one tick, continues, or edits the breakpoints.

Each node's `tick` is wrapped (an instance attribute shadowing the method, which the parent
calls), so the pause happens inside the root's tick, before that node's own work. The runner
thread blocks there: no node ticks and the robot is not stepped, so the simulated clock stops
with the tree (on hardware the robot holds, as between commands). The page's requests come on
the viewer's threads; a lock and condition hand them over.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

from py_trees.behaviour import Behaviour

from crux.runner import Runner, preorder

WAKE_S = 0.2  # a paused run re-checks for Ctrl-C (runner.interrupt) this often
ACTIONS = ("step", "continue", "add", "remove")


class Debugger:
    """Pause points of one runner. `on_pause` runs on the runner's thread when it pauses
    (the trace writer commits there, so the page sees the last ticks)."""

    def __init__(
        self, runner: Runner, breakpoints: list[str], on_pause: Callable[[], None] | None = None
    ) -> None:
        self.runner = runner
        self.paths = {runner.tree.info(n).path: n for n in preorder(runner.tree.root)}
        unknown = [p for p in breakpoints if p not in self.paths]
        if unknown:
            raise ValueError(f"no node {', '.join(unknown)} in the tree")
        self.breakpoints = set(breakpoints)
        self.on_pause = on_pause
        self.paused_at: str | None = None  # the node the run waits before
        self._step = False  # pause before the next tick's root
        self._go = False
        self._cond = threading.Condition()
        root = runner.tree.root
        for path, node in self.paths.items():
            node.tick = self._gated(node, path, node.tick, node is root)  # type: ignore[method-assign]

    def _gated(
        self, node: Behaviour, path: str, tick: Callable[[], Iterator[Behaviour]], root: bool
    ) -> Callable[[], Iterator[Behaviour]]:
        def gated() -> Iterator[Behaviour]:
            if path in self.breakpoints or (root and self._step):
                self._pause(path)
            yield from tick()

        return gated

    def _pause(self, path: str) -> None:
        if self.on_pause is not None:
            self.on_pause()
        start = time.monotonic()
        with self._cond:
            self.paused_at, self._step, self._go = path, False, False
            self._cond.notify_all()
            while not self._go and not self.runner.interrupted:
                self._cond.wait(WAKE_S)
            self.paused_at = None
        self.runner.paused_s += time.monotonic() - start

    def command(self, action: str, path: str | None = None) -> dict[str, Any]:
        """One request from the page: step (one tick, then pause before the next), continue,
        add or remove a breakpoint (a node path). Raises ValueError on anything else."""
        if action not in ACTIONS:
            raise ValueError(f"action must be one of {', '.join(ACTIONS)}, got {action!r}")
        with self._cond:
            if action in ("add", "remove"):
                if path not in self.paths:
                    raise ValueError(f"no node {path!r} in the tree")
                if action == "add":
                    self.breakpoints.add(path)
                else:
                    self.breakpoints.discard(path)
            elif self.paused_at is not None:
                self._step, self._go = action == "step", True
                self._cond.notify_all()
        return self.state()

    def state(self) -> dict[str, Any]:
        """`/api/debug`: where the run waits (null while it runs), the tick it waits in, the
        breakpoints."""
        return {
            "paused_at": self.paused_at,
            "tick": self.runner.ticks,
            "breakpoints": sorted(self.breakpoints),
        }
