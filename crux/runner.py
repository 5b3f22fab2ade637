"""Run a compiled tree to completion: tick, advance time, collect statistics and the cause.

The library entry point for `crux run` and for evaluation:

    result = Runner(compile_tree(path, task=spec, context=ctx)).run()
    result.outcome, result.failure.path, result.failure.reason, result.stats

Time: before each tick the runner sets `context.time`, which is `ticks / rate` without a
robot and `robot.state().time` with one; after each tick it calls `robot.step()` (one
control period) or advances the tick count. With a robot the rate is its control rate
(1 / `robot.period`); another rate is refused rather than silently mis-timing leaves. The
wall clock is only used to pace ticks when `realtime` is set and to time each node's work.

Safety: when the robot is under a safety envelope (`skills.safety.SafeRobot`, which `crux run`
and `crux eval` always use) and it stops, the run ends after that tick with outcome
`safety_stop`: the tree is halted through its halt path and the failure names the limit, the
value, the bound and the time. What the robot's wrappers report (`RobotEvent`s: the stop, a
watchdog hold, injected faults) is written to the blackboard as `/<source>/<kind>` by a client
named after the source, so the trace records it with the tick.

Failure cause: a node "originates" a FAILURE when it fails while none of its children did
(a leaf, a timeout that fired, an inverter); the last such node's path and
`feedback_message` are the run's failure reason.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from enum import StrEnum

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from crux.compiler import CompiledTree
from skills.safety import RobotEvent, SafetyStop, envelope_of


class RunStatus(StrEnum):
    """How a tree run ended (`RunResult.outcome`, the `outcome` of a trial row)."""

    SUCCESS = "success"
    FAILURE = "failure"
    MAX_TICKS = "max_ticks"  # still RUNNING after the tick budget: halted, counts as failure
    INTERRUPTED = "interrupted"  # SIGINT or `interrupt()`: halted
    SAFETY_STOP = "safety_stop"  # the safety envelope stopped the robot: halted


DEFAULT_RATE = 15.0  # Hz, the policy rate (the paper's): one control period per tick
EXIT_CODES = {
    RunStatus.SUCCESS: 0,
    RunStatus.FAILURE: 1,
    RunStatus.MAX_TICKS: 1,
    RunStatus.INTERRUPTED: 130,
    RunStatus.SAFETY_STOP: 1,
}
SAFETY_PATH = "safety"  # the failure path of a safety stop: no node failed


@dataclass
class NodeStats:
    """Per-node counters.

    `self_time` sums, per tick, the perf_counter time from the previous node's completion to
    this node's: its own work with its children's excluded (the runner's bookkeeping, well
    under a microsecond per node, is included).
    """

    path: str
    type: str
    ticks: int = 0
    successes: int = 0
    failures: int = 0
    self_time: float = 0.0  # s
    max_time: float = 0.0  # s, longest single tick

    @property
    def mean_time(self) -> float:
        return self.self_time / self.ticks if self.ticks else 0.0


@dataclass(frozen=True)
class Failure:
    path: str
    reason: str
    tick: int
    time: float


@dataclass
class RunResult:
    outcome: RunStatus
    ticks: int
    time: float  # tree/robot time at the end, s
    failure: Failure | None
    stats: list[NodeStats]
    halted: list[str] = field(default_factory=list)  # leaves halted at the end
    safety: SafetyStop | None = None  # what stopped the robot (outcome safety_stop)

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self.outcome]


def preorder(root: Behaviour) -> Iterator[Behaviour]:
    """Nodes in reading order (py_trees' `iterate` is post-order)."""
    yield root
    for child in root.children:
        yield from preorder(child)


class Runner:
    """Ticks one compiled tree. Starts from an empty blackboard (seed it after construction)."""

    def __init__(
        self,
        tree: CompiledTree,
        *,
        rate: float | None = None,
        max_ticks: int | None = None,
        realtime: bool = False,
        on_tick: Callable[[Runner], None] | None = None,
    ):
        robot = tree.context.robot
        robot_rate = 1.0 / robot.period if robot is not None else None
        rate = rate if rate is not None else robot_rate or DEFAULT_RATE
        if rate <= 0:
            raise ValueError(f"rate must be > 0 Hz, got {rate}")
        if robot_rate is not None and abs(rate - robot_rate) > 1e-6 * robot_rate:
            raise ValueError(f"rate {rate} Hz does not match the robot's {robot_rate:g} Hz period")
        self.tree = tree
        self.context = tree.context
        self.context.rate = rate
        self.rate = rate
        self.max_ticks = max_ticks
        self.realtime = realtime
        self.on_tick = on_tick
        self.ticks = 0
        self.failure: Failure | None = None
        self._interrupted = False
        self.paused_s = 0.0  # wall time the tree spent paused (crux.debugger): not paced
        self.envelope = envelope_of(robot)
        self._boards: dict[str, py_trees.blackboard.Client] = {}
        self._stats = {  # keyed by node: identity hashing, cheaper than the uuid per tick
            node: NodeStats(tree.info(node).path, tree.info(node).type)
            for node in preorder(tree.root)
        }
        py_trees.blackboard.Blackboard.storage.clear()

    def interrupt(self) -> None:
        """Ask the run to stop before the next tick (safe to call from a signal handler)."""
        self._interrupted = True

    @property
    def interrupted(self) -> bool:
        return self._interrupted

    def clock(self) -> float:
        robot = self.context.robot
        return robot.state().time if robot is not None else self.ticks / self.rate

    def tick(self) -> Status:
        """One tick of the root, then one control period."""
        self.context.time = now = self.clock()
        stats = self._stats
        success, failure = Status.SUCCESS, Status.FAILURE
        origin = None
        clock = time.perf_counter
        last = clock()
        for node in self.tree.root.tick():
            t = clock()
            s = stats[node]
            dt = t - last
            s.ticks += 1
            s.self_time += dt
            if dt > s.max_time:
                s.max_time = dt
            status = node.status
            if status is success:
                s.successes += 1
            elif status is failure:
                s.failures += 1
                if not node.children or not any(c.status is failure for c in node.children):
                    origin = node
            last = t  # one clock read per node: its share includes this bookkeeping
        if origin is not None:
            reason = origin.feedback_message or "returned FAILURE"
            self.failure = Failure(stats[origin].path, reason, self.ticks, now)
        self.ticks += 1
        if self.context.robot is not None:
            self.context.robot.step()
        return self.tree.root.status

    def post(self, event: RobotEvent) -> None:
        """Write a robot event on the blackboard (`/<source>/<kind>` = its text)."""
        board = self._boards.get(event.source)
        if board is None:
            board = self._boards[event.source] = py_trees.blackboard.Client(name=event.source)
        key = f"/{event.source}/{event.kind}"
        if not board.is_registered(key, py_trees.common.Access.WRITE):
            board.register_key(key, access=py_trees.common.Access.WRITE)
        board.set(key, f"t={event.time:.3f} s: {event.detail}")

    def _safety(self) -> SafetyStop | None:
        """Post the envelope's new events; its stop, if it stopped."""
        env = self.envelope
        if env is None:
            return None
        for event in env.events:
            self.post(event)
        env.events.clear()
        return env.stop

    def halt(self) -> list[str]:
        """Halt every RUNNING leaf through its halt path; the paths halted."""
        running = [self.tree.info(n).path for n in self.tree.leaves() if n.status == Status.RUNNING]
        if self.tree.root.status != Status.INVALID:
            self.tree.root.stop(Status.INVALID)
        return running

    def tip(self) -> str | None:
        """Path of the deepest node that ran this tick."""
        tip = self.tree.root.tip()
        return self.tree.info(tip).path if tip is not None else None

    def run(self) -> RunResult:
        """Tick until SUCCESS, FAILURE, the tick budget or an interrupt."""
        start = time.monotonic()
        status = Status.RUNNING
        halted: list[str] = []
        stop: SafetyStop | None = None
        try:
            while not self._interrupted:
                if self.max_ticks is not None and self.ticks >= self.max_ticks:
                    break
                status = self.tick()
                stop = self._safety()
                if stop is not None:
                    status = Status.RUNNING  # whatever the tree said: the robot stopped
                if self.on_tick is not None:
                    self.on_tick(self)
                if stop is not None or status in (Status.SUCCESS, Status.FAILURE):
                    break
                if self.realtime:
                    due = start + self.paused_s + self.ticks / self.rate
                    time.sleep(max(0.0, due - time.monotonic()))
        finally:
            if status not in (Status.SUCCESS, Status.FAILURE):
                halted = self.halt()  # also on exceptions: leave the robot holding still
        if stop is not None:
            outcome = RunStatus.SAFETY_STOP
            self.failure = Failure(SAFETY_PATH, stop.describe(), self.ticks - 1, stop.time)
        elif status == Status.SUCCESS:
            outcome = RunStatus.SUCCESS
        elif status == Status.FAILURE:
            outcome = RunStatus.FAILURE
        elif self._interrupted:
            outcome = RunStatus.INTERRUPTED
        else:
            outcome = RunStatus.MAX_TICKS
            self.failure = Failure(
                self.tree.info(self.tree.root).path,
                f"still RUNNING after {self.ticks} ticks (--max-ticks)",
                self.ticks,
                self.clock(),
            )
        return RunResult(
            outcome,
            self.ticks,
            self.clock(),
            self.failure if outcome != RunStatus.SUCCESS else None,
            list(self._stats.values()),
            halted,
            stop,
        )
