"""The persisted run trace: `runs/<id>/trace.sqlite`, written tick by tick while a tree runs.

Plain SQLite (stdlib `sqlite3`, WAL), one file per run folder, several trials per file
(evaluation workers append to it concurrently). Times are
seconds: `tree_time` is what the leaves saw in that tick (`RunContext.time`), `sim_time` the
robot clock after the tick's control period. Statuses are py_trees' names (SUCCESS,
FAILURE, RUNNING, INVALID). Schema (version 1):

    meta(key TEXT PRIMARY KEY, value TEXT)            -- schema_version, tree, task, ...
    trials(trial INT PRIMARY KEY, seed INT)           -- one row per trial in the file
    nodes(trial INT, path TEXT, type TEXT, depth INT, ord INT)   -- the tree, reading order
    ticks(trial INT, tick INT, tree_time REAL, sim_time REAL, status TEXT,
          ee_x, ee_y, ee_z, ee_qw, ee_qx, ee_qy, ee_qz REAL,    -- TCP pose, base frame
          fx, fy, fz, tx, ty, tz REAL,                           -- tared F/T (skills.robot)
          gripper_width REAL, gripper_grasping INT)   -- sensor columns NULL without a robot
    status_changes(trial INT, tick INT, tree_time REAL, path TEXT, old TEXT, new TEXT,
                   duration REAL, feedback TEXT)
        -- a node's status differs from the previous tick's end; `duration` is how long (s,
        -- tree time) it held `old`; `feedback` is its feedback_message after the tick

Statuses are sampled at the end of each tick, so a node that starts and finishes within one
tick shows a single change (INVALID -> SUCCESS). A later viewer reads this file; keep
additions backward compatible (new tables or nullable columns, bump schema_version).
"""

from __future__ import annotations

import sqlite3
from pathlib import Path
from typing import Any

from py_trees.common import Status

from crux.runner import Runner, preorder
from skills.robot import RobotState

SCHEMA_VERSION = 1
BUSY_TIMEOUT_S = 60.0  # evaluation workers append to one file: wait for each other's commits

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS trials (trial INTEGER PRIMARY KEY, seed INTEGER);
CREATE TABLE IF NOT EXISTS nodes (trial INTEGER, path TEXT, type TEXT, depth INTEGER,
    ord INTEGER, PRIMARY KEY (trial, path));
CREATE TABLE IF NOT EXISTS ticks (trial INTEGER, tick INTEGER, tree_time REAL, sim_time REAL,
    status TEXT, ee_x REAL, ee_y REAL, ee_z REAL, ee_qw REAL, ee_qx REAL, ee_qy REAL,
    ee_qz REAL, fx REAL, fy REAL, fz REAL, tx REAL, ty REAL, tz REAL, gripper_width REAL,
    gripper_grasping INTEGER, PRIMARY KEY (trial, tick));
CREATE TABLE IF NOT EXISTS status_changes (trial INTEGER, tick INTEGER, tree_time REAL,
    path TEXT, old TEXT, new TEXT, duration REAL, feedback TEXT);
CREATE INDEX IF NOT EXISTS status_changes_path ON status_changes (trial, path);
"""


class TraceWriter:
    """Appends one trial's ticks to a trace file; pass `record` as (part of) `on_tick`.
    `meta` describes the run (the same for every trial of the file)."""

    def __init__(
        self,
        path: Path | str,
        runner: Runner,
        trial: int = 0,
        seed: int | None = None,
        meta: dict[str, Any] | None = None,
    ) -> None:
        self.path = Path(path)
        self.trial = trial
        self._db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S)
        self._db.execute("PRAGMA journal_mode=WAL")  # short per-tick commits, no fsync each
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.executescript(_SCHEMA)
        rows = {"schema_version": SCHEMA_VERSION, **(meta or {})}
        self._db.executemany(
            "INSERT OR REPLACE INTO meta VALUES (?, ?)", [(k, str(v)) for k, v in rows.items()]
        )
        self._db.execute("INSERT OR REPLACE INTO trials VALUES (?, ?)", (trial, seed))
        tree = runner.tree
        self._nodes = list(preorder(tree.root))
        self._paths = [tree.info(n).path for n in self._nodes]
        self._db.executemany(
            "INSERT OR REPLACE INTO nodes VALUES (?, ?, ?, ?, ?)",
            [
                (trial, p, tree.info(n).type, p.count("/"), i)
                for i, (n, p) in enumerate(zip(self._nodes, self._paths, strict=True))
            ],
        )
        self._last = [Status.INVALID] * len(self._nodes)
        self._since: list[float] | None = None  # when each node took its last status

    def record(self, runner: Runner, state: RobotState | None = None) -> None:
        """After each tick (and its control period): one tick row and the status changes,
        committed at once (a crash loses at most the tick in flight). `state`: the robot's
        state after the tick if the caller has it already (read here otherwise)."""
        tick = runner.ticks - 1
        now = runner.context.time
        robot = runner.context.robot
        sensors: list[Any] = [None] * 15
        sim_time = now
        if robot is not None:
            s = state if state is not None else robot.state()
            sim_time = s.time
            sensors = [
                *s.ee_pose.p.tolist(),
                *s.ee_pose.q.tolist(),
                *s.wrench.tolist(),
                s.gripper_width,
                int(s.gripper_grasping),
            ]
        root = runner.tree.root.status.name
        self._db.execute(
            "INSERT INTO ticks VALUES (" + ",".join("?" * 20) + ")",
            (self.trial, tick, now, sim_time, root, *sensors),
        )
        if self._since is None:
            self._since = [now] * len(self._nodes)
        changes = []
        for i, node in enumerate(self._nodes):
            status = node.status
            if status is not self._last[i]:
                changes.append(
                    (
                        self.trial,
                        tick,
                        now,
                        self._paths[i],
                        self._last[i].name,
                        status.name,
                        now - self._since[i],
                        node.feedback_message,
                    )
                )
                self._last[i], self._since[i] = status, now
        if changes:
            self._db.executemany("INSERT INTO status_changes VALUES (?,?,?,?,?,?,?,?)", changes)
        self._db.commit()

    def close(self) -> None:
        self._db.commit()
        self._db.close()


def read_table(path: Path | str, table: str) -> list[dict[str, Any]]:
    """All rows of one trace table as dicts (for reports, tests and the viewer)."""
    if table not in ("meta", "trials", "nodes", "ticks", "status_changes"):
        raise ValueError(f"no table {table!r} in a trace")
    db = sqlite3.connect(Path(path))
    db.row_factory = sqlite3.Row
    try:
        return [dict(r) for r in db.execute(f"SELECT * FROM {table}")]
    finally:
        db.close()
