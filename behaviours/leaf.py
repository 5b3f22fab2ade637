"""The base class of every registered leaf: typed config, run context, a distinct halt path.

py_trees calls `terminate(INVALID)` both when a finished node is reset and when a RUNNING
node is preempted (a guard fires, a timeout, a fallback switches, Ctrl-C). Skills must tell
the two apart: preemption must stop motion and hold the pose. `Leaf.terminate` maps
"was RUNNING and goes INVALID" to `halt()`, which therefore runs exactly once per preemption.

A leaf overrides `initialise()` (fresh start), `update()` (one tick, never blocking) and
`halt()`; it must not override `terminate()`. On FAILURE it says why in `feedback_message`
(use `self.fail(reason)`); the runner reports the last failing leaf's path and reason.
"""

from __future__ import annotations

import logging
from typing import Any, ClassVar, Generic, TypeVar

import py_trees
from py_trees.common import Access, Status
from pydantic import ConfigDict

from behaviours.context import RunContext
from skills.user_model import UserModel

log = logging.getLogger("crux.tree")


class LeafConfig(UserModel):
    """Base of leaf configs: unknown keys are errors, values are immutable once loaded."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class NoParams(LeafConfig):
    """Config of a leaf that takes no parameters."""


C = TypeVar("C", bound=LeafConfig)


class Leaf(py_trees.behaviour.Behaviour, Generic[C]):
    """A py_trees behaviour built from a validated config and the shared run context.

    `path` is the node's unique path in the compiled tree (`main/retry/grasp`), set by the
    compiler; use it in log lines and reasons. Blackboard access goes through `read`/`write`
    so that py_trees' activity stream attributes every access to this leaf.
    """

    Config: ClassVar[type[LeafConfig]] = NoParams

    def __init__(self, name: str, config: C, context: RunContext) -> None:
        super().__init__(name)
        self.config: C = config
        self.context = context
        self.path = name
        self._board: py_trees.blackboard.Client | None = None  # attached on first use

    def halt(self) -> None:
        """Preempted while RUNNING: stop what was started (hold the pose). Called once."""

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.halt()

    def fail(self, reason: str) -> Status:
        """Return FAILURE with a human-readable reason for the run report."""
        self.feedback_message = reason
        return Status.FAILURE

    def read(self, key: str) -> Any:
        """Blackboard value of `key`; raises KeyError when it was never written."""
        return self._client(key, Access.READ).get(key)

    def write(self, key: str, value: Any) -> None:
        """Write `key` on the blackboard."""
        self._client(key, Access.WRITE).set(key, value)

    def _client(self, key: str, access: Access) -> py_trees.blackboard.Client:
        if self._board is None:
            self._board = self.attach_blackboard_client(name=self.path)
        if not self._board.is_registered(key, access):
            self._board.register_key(key, access=access)
        return self._board
