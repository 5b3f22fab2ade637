"""The base class of every registered leaf: typed config, run context, a distinct halt path.

py_trees calls `terminate(INVALID)` both when a finished node is reset and when a RUNNING
node is preempted (a guard fires, a timeout, a fallback switches, Ctrl-C). Skills must tell
the two apart: preemption must stop motion and hold the pose. `Leaf.terminate` maps
"was RUNNING and goes INVALID" to `halt()`, which therefore runs exactly once per preemption.

A leaf overrides `initialise()` (fresh start), `update()` (one tick, never blocking) and
`halt()`; it must not override `terminate()`. On FAILURE it says why in `feedback_message`
(use `self.fail(reason)`); the runner reports the last failing leaf's path and reason.

A leaf whose `initialise` or `update` raises (a damaged policy file, a skill's bug) fails that
tick with the exception as its reason, after `halt()` so the robot holds its pose: the tree's
fallbacks get their chance and the run ends with a report, never a traceback.

Params that name something the task spec defines (an object, a camera) are typed with
`ObjectName` / `CameraName`: the `TaskName` marker tells the compiler to check the name
against the task at load time, with did-you-mean.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Generic, TypeVar

import py_trees
from py_trees.common import Access, Status
from pydantic import ConfigDict, Field

from behaviours.context import RunContext
from behaviours.ports import Bound, Port, absolute
from skills.user_model import UserModel

log = logging.getLogger("crux.tree")
REASON_CHARS = 300  # an exception's text in a failure reason (a pydantic error can be pages)


@dataclass(frozen=True)
class TaskName:
    """Marks a leaf param whose value names an entry the task spec defines.

    `section` is the dotted path of the mapping (or list) of names in the task spec
    (`objects`, `robot.cameras`); `what` names the kind in messages. The compiler checks the
    value against it whenever a task is given, so a misspelt name fails at load time.
    """

    section: str
    what: str


ObjectName = Annotated[
    str,
    Field(min_length=1, description="an object of the task spec"),
    TaskName("objects", "object"),
]
CameraName = Annotated[
    str,
    Field(min_length=1, description="a camera of the task's robot"),
    TaskName("robot.cameras", "camera"),
]


class LeafConfig(UserModel):
    """Base of leaf configs: unknown keys are errors, values are immutable once loaded.

    `renamed_params` maps a param a leaf no longer takes to what to write instead: the
    compiler says so at the old name's line, so an old tree file gets told the new name."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    renamed_params: ClassVar[dict[str, str]] = {}


class NoParams(LeafConfig):
    """Config of a leaf that takes no parameters."""


C = TypeVar("C", bound=LeafConfig)


class Leaf(py_trees.behaviour.Behaviour, Generic[C]):
    """A py_trees behaviour built from a validated config and the shared run context.

    `path` is the node's unique path in the compiled tree (`main/retry/grasp`), set by the
    compiler; use it in log lines and reasons. Blackboard access goes through `read`/`write`
    so that py_trees' activity stream attributes every access to this leaf, and so that a
    tree's remapping of a port (`bind`) sends the port's default key to the tree's key.
    `ports` declares every key the leaf reads or writes (`behaviours.ports`).
    """

    Config: ClassVar[type[LeafConfig]] = NoParams
    ports: ClassVar[tuple[Port, ...]] = ()

    @classmethod
    def ports_of(cls, config: LeafConfig) -> tuple[Port, ...]:
        """The ports of a leaf with `config`: `ports`, unless the keys are in its params' text."""
        return cls.ports

    def __init__(self, name: str, config: C, context: RunContext) -> None:
        super().__init__(name)
        self.config: C = config
        self.context = context
        self.path = name
        self._board: py_trees.blackboard.Client | None = None  # attached on first use
        self._remap: dict[tuple[Access, str], str] = {}  # (access, default key) -> tree's key

    def bind(self, ports: Sequence[Bound]) -> None:
        """Read and write the remapped ports at the tree's keys (the compiler calls this)."""
        for b in ports:
            if b.remapped:
                access = Access.READ if b.port.direction == "input" else Access.WRITE
                self._remap[(access, b.default)] = b.key

    def halt(self) -> None:
        """Preempted while RUNNING: stop what was started (hold the pose). Called once."""

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        """py_trees' tick, except that an exception from `initialise`/`update` fails the leaf."""
        try:
            if self.status != Status.RUNNING:
                self.initialise()
            new_status = self.update()
        except Exception as err:  # any leaf bug or bad file: FAILURE, never a dead run
            new_status = self._raised(err)
        if not isinstance(new_status, Status):
            log.error("%s: update() returned %r, not a Status", self.path, new_status)
            new_status = Status.INVALID
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def _raised(self, err: Exception) -> Status:
        """Hold the pose, log, and fail with the exception as the reason."""
        log.debug("%s raised", self.path, exc_info=err)
        try:
            self.halt()  # a skill may have started moving before it raised
        except Exception:
            log.exception("%s: halt after an exception raised too", self.path)
        text = str(err)
        if len(text) > REASON_CHARS:
            text = text[: REASON_CHARS - 3] + "..."
        reason = f"raised {type(err).__name__}: {text}" if text else f"raised {type(err).__name__}"
        log.warning("%s: %s", self.path, reason)
        return self.fail(reason)

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.halt()

    def fail(self, reason: str) -> Status:
        """Return FAILURE with a human-readable reason for the run report."""
        self.feedback_message = reason
        return Status.FAILURE

    def read(self, key: str) -> Any:
        """Blackboard value of `key`; raises KeyError when it was never written."""
        key = self._remap.get((Access.READ, absolute(key)), key)
        return self._client(key, Access.READ).get(key)

    def write(self, key: str, value: Any) -> None:
        """Write `key` on the blackboard."""
        key = self._remap.get((Access.WRITE, absolute(key)), key)
        self._client(key, Access.WRITE).set(key, value)

    def _client(self, key: str, access: Access) -> py_trees.blackboard.Client:
        if self._board is None:
            self._board = self.attach_blackboard_client(name=self.path)
        if not self._board.is_registered(key, access):
            self._board.register_key(key, access=access)
        return self._board
