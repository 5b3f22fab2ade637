"""What a trace says about one trial: per-node RUNNING time and outcome counts, and failures.

Shared by `crux trace summary` and the viewer's API so that both name the same failing
nodes. Works on schema version 1 (only `nodes`, `ticks` and `status_changes` are needed).

A failure "originates" at a node that changed to FAILURE in a tick in which none of its
children did (a leaf, a timeout that fired, an inverter): the same rule as the runner's
failure cause, applied to every failure instead of the last one.
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass
class NodeSummary:
    """Counts are transitions into SUCCESS/FAILURE as sampled at the end of each tick."""

    path: str
    type: str
    running_time: float = 0.0  # s of tree time spent RUNNING
    successes: int = 0
    failures: int = 0


@dataclass(frozen=True)
class TraceFailure:
    path: str
    reason: str
    tick: int
    tree_time: float


@dataclass
class TrialSummary:
    trial: int
    ticks: int
    end_time: float  # tree time of the last tick, s
    outcome: str  # root status after the last tick
    nodes: list[NodeSummary] = field(default_factory=list)
    failures: list[TraceFailure] = field(default_factory=list)


def connect(path: Path | str) -> sqlite3.Connection:
    """A read-only connection (the run may still be writing: WAL readers do not block it)."""
    db = sqlite3.connect(f"file:{Path(path).resolve()}?mode=ro", uri=True, timeout=10.0)
    db.row_factory = sqlite3.Row
    return db


def trials(db: sqlite3.Connection) -> list[int]:
    return [r[0] for r in db.execute("SELECT DISTINCT trial FROM nodes ORDER BY trial")]


def parent(path: str) -> str | None:
    head, sep, _ = path.rpartition("/")
    return head if sep else None


def origins(changes: list[dict[str, Any]]) -> list[TraceFailure]:
    """The failures that originate at a node (see the module docstring), in tick order."""
    failed = {(c["tick"], c["path"]) for c in changes if c["new"] == "FAILURE"}
    failed_parents = {(tick, parent(path)) for tick, path in failed}
    return [
        TraceFailure(c["path"], c["feedback"] or "returned FAILURE", c["tick"], c["tree_time"])
        for c in changes
        if c["new"] == "FAILURE" and (c["tick"], c["path"]) not in failed_parents
    ]


def summarise(db: sqlite3.Connection, trial: int) -> TrialSummary:
    """Per-node RUNNING time (closed at the last tick for nodes still RUNNING) and failures."""
    nodes = db.execute("SELECT path, type FROM nodes WHERE trial=? ORDER BY ord", (trial,))
    by_path = {r["path"]: NodeSummary(r["path"], r["type"]) for r in nodes}
    last = db.execute(
        "SELECT tick, tree_time, status FROM ticks WHERE trial=? ORDER BY tick DESC LIMIT 1",
        (trial,),
    ).fetchone()
    changes = [
        dict(r)
        for r in db.execute(
            "SELECT tick, tree_time, path, old, new, duration, feedback FROM status_changes "
            "WHERE trial=? ORDER BY rowid",
            (trial,),
        )
    ]
    running_since: dict[str, float] = {}
    for c in changes:
        node = by_path.get(c["path"])
        if node is None:
            continue
        if c["old"] == "RUNNING":
            node.running_time += c["duration"]
            running_since.pop(c["path"], None)
        if c["new"] == "RUNNING":
            running_since[c["path"]] = c["tree_time"]
        elif c["new"] == "SUCCESS":
            node.successes += 1
        elif c["new"] == "FAILURE":
            node.failures += 1
    end = last["tree_time"] if last is not None else 0.0
    for path, since in running_since.items():
        by_path[path].running_time += end - since
    return TrialSummary(
        trial,
        last["tick"] + 1 if last is not None else 0,
        end,
        last["status"] if last is not None else "INVALID",
        list(by_path.values()),
        origins(changes),
    )
