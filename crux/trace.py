"""The persisted run trace: `runs/<id>/trace.sqlite`, written tick by tick while a tree runs.

Plain SQLite (stdlib `sqlite3`, WAL), one file per run folder, several trials per file
(evaluation workers append to it concurrently). Times are
seconds: `tree_time` is what the leaves saw in that tick (`RunContext.time`), `sim_time` the
robot clock after the tick's control period. Statuses are py_trees' names (SUCCESS,
FAILURE, RUNNING, INVALID). Schema (version 2; `docs/trace.md` is the reference):

    meta(key TEXT PRIMARY KEY, value TEXT)            -- schema_version, tree, task, ...
    trials(trial INT PRIMARY KEY, seed INT)           -- one row per trial in the file
    nodes(trial INT, path TEXT, type TEXT, depth INT, ord INT,   -- the tree, reading order
          params TEXT, reads TEXT, writes TEXT)       -- v2: JSON params, blackboard keys
    ticks(trial INT, tick INT, tree_time REAL, sim_time REAL, status TEXT,
          ee_x, ee_y, ee_z, ee_qw, ee_qx, ee_qy, ee_qz REAL,    -- TCP pose, base frame
          fx, fy, fz, tx, ty, tz REAL,                           -- tared F/T (skills.robot)
          gripper_width REAL, gripper_grasping INT,   -- sensor columns NULL without a robot
          q REAL)                          -- v2: blackboard q_value or */q (finite), or NULL
    status_changes(trial INT, tick INT, tree_time REAL, path TEXT, old TEXT, new TEXT,
                   duration REAL, feedback TEXT)
        -- a node's status differs from the previous tick's end; `duration` is how long (s,
        -- tree time) it held `old`; `feedback` is its feedback_message after the tick
    blackboard(trial INT, tick INT, tree_time REAL, key TEXT, writer TEXT, value TEXT)
        -- v2: every write, from py_trees' activity stream; `value` a short summary
    frames(trial INT, tick INT, camera TEXT, file TEXT)
        -- v2: a wrist JPEG every `frames_every` ticks, `file` relative to the trace's folder

Statuses are sampled at the end of each tick, so a node that starts and finishes within one
tick shows a single change (INVALID -> SUCCESS). The viewer reads this file; keep
additions backward compatible (new tables or nullable columns, bump schema_version).
"""

from __future__ import annotations

import json
import math
import sqlite3
import time
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from py_trees.blackboard import ActivityType, Blackboard
from py_trees.common import Status

from crux.runner import Runner, preorder
from crux.trace_limits import limits
from skills.robot import RobotState

SCHEMA_VERSION = 2
BUSY_TIMEOUT_S = 60.0  # evaluation workers append to one file: wait for each other's commits
COMMIT_EVERY_S = 0.25  # wall time between commits: a commit per tick cost ~5 % of a sim tick
FRAMES_EVERY = 15  # ticks between wrist frames: 1 Hz at the 15 Hz policy rate
FRAME_CAMERA = "wrist"
Q_KEY = "/q_value"  # the Q-success estimate on the blackboard: this key or any ending in /q
Q_SUFFIX = "/q"  # behaviours.learned writes /learned/<object>/q
VALUE_CHARS = 200  # blackboard value summaries are cut to this length
STREAM_SIZE = 100_000  # activity stream capacity; drained every tick
_WRITES = (ActivityType.WRITE.value, ActivityType.INITIALISED.value)  # items hold .value

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS trials (trial INTEGER PRIMARY KEY, seed INTEGER);
CREATE TABLE IF NOT EXISTS nodes (trial INTEGER, path TEXT, type TEXT, depth INTEGER,
    ord INTEGER, params TEXT, reads TEXT, writes TEXT, PRIMARY KEY (trial, path));
CREATE TABLE IF NOT EXISTS ticks (trial INTEGER, tick INTEGER, tree_time REAL, sim_time REAL,
    status TEXT, ee_x REAL, ee_y REAL, ee_z REAL, ee_qw REAL, ee_qx REAL, ee_qy REAL,
    ee_qz REAL, fx REAL, fy REAL, fz REAL, tx REAL, ty REAL, tz REAL, gripper_width REAL,
    gripper_grasping INTEGER, q REAL, PRIMARY KEY (trial, tick));
CREATE TABLE IF NOT EXISTS status_changes (trial INTEGER, tick INTEGER, tree_time REAL,
    path TEXT, old TEXT, new TEXT, duration REAL, feedback TEXT);
CREATE INDEX IF NOT EXISTS status_changes_path ON status_changes (trial, path);
CREATE TABLE IF NOT EXISTS blackboard (trial INTEGER, tick INTEGER, tree_time REAL,
    key TEXT, writer TEXT, value TEXT);
CREATE TABLE IF NOT EXISTS frames (trial INTEGER, tick INTEGER, camera TEXT, file TEXT,
    PRIMARY KEY (trial, tick, camera));
"""
_TRIAL_TABLES = ("nodes", "ticks", "status_changes", "blackboard", "frames")  # keyed by trial
_INSERTS = {  # the tables `record` appends to, written in one executemany each per commit
    "ticks": "INSERT INTO ticks VALUES (" + ",".join("?" * 21) + ")",
    "status_changes": "INSERT INTO status_changes VALUES (?,?,?,?,?,?,?,?)",
    "blackboard": "INSERT INTO blackboard VALUES (?,?,?,?,?,?)",
    "frames": "INSERT OR REPLACE INTO frames VALUES (?, ?, ?, ?)",
}


def summarise_value(value: Any) -> str:
    """A short, readable text for a blackboard value (arrays: shape, dtype, first values)."""
    if isinstance(value, np.ndarray):
        head = np.array2string(value.ravel()[:6], precision=4, separator=", ")
        text = f"array{value.shape} {value.dtype} {head}"
    else:
        text = repr(value)
    return text if len(text) <= VALUE_CHARS else text[: VALUE_CHARS - 1] + "…"


class TraceWriter:
    """Appends one trial's ticks to a trace file; pass `record` as (part of) `on_tick`.
    `meta` describes the run (the same for every trial of the file). With a robot, a wrist
    frame every `frames_every` ticks (0: none) goes to `frames/` beside the trace file."""

    def __init__(
        self,
        path: Path | str,
        runner: Runner,
        trial: int = 0,
        seed: int | None = None,
        meta: dict[str, Any] | None = None,
        *,
        frames_every: int = FRAMES_EVERY,
    ) -> None:
        self.path = Path(path)
        self.trial = trial
        self.frames_every = frames_every
        self._db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT_S)
        self._db.execute("PRAGMA journal_mode=WAL")  # short per-tick commits, no fsync each
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.executescript(_SCHEMA)
        for table in _TRIAL_TABLES:  # recorded again (a resumed evaluation): the new replaces it
            self._db.execute(f"DELETE FROM {table} WHERE trial = ?", (trial,))
        rows = {"schema_version": SCHEMA_VERSION, **limits(runner), **(meta or {})}
        self._db.executemany(
            "INSERT OR REPLACE INTO meta VALUES (?, ?)", [(k, str(v)) for k, v in rows.items()]
        )
        self._db.execute("INSERT OR REPLACE INTO trials VALUES (?, ?)", (trial, seed))
        tree = runner.tree
        self._nodes = list(preorder(tree.root))
        self._paths = [tree.info(n).path for n in self._nodes]
        self._db.executemany(
            "INSERT OR REPLACE INTO nodes VALUES (?, ?, ?, ?, ?, ?, NULL, NULL)",
            [
                (trial, p, tree.info(n).type, p.count("/"), i, _json(tree.info(n).params))
                for i, (n, p) in enumerate(zip(self._nodes, self._paths, strict=True))
            ],
        )
        self._db.commit()  # the run's description is visible before its first tick
        self._committed = time.monotonic()
        self._last = [Status.INVALID] * len(self._nodes)
        self._since: list[float] | None = None  # when each node took its last status
        self._keys_seen = -1  # blackboard registrations last written to `nodes`
        self._storage_keys: tuple[str, ...] = ()  # Blackboard.storage's keys at the last tick
        self._q_key: str | None = None  # the first of them that holds the Q estimate
        self._rows: dict[str, list[tuple[Any, ...]]] = {t: [] for t in _INSERTS}  # uncommitted
        self._own_stream = Blackboard.activity_stream is None  # py_trees' is process-wide
        if self._own_stream:
            Blackboard.enable_activity_stream(STREAM_SIZE)
        assert Blackboard.activity_stream is not None  # ours, or the one already on
        Blackboard.activity_stream.clear()

    def record(self, runner: Runner, state: RobotState | None = None) -> None:
        """After each tick (and its control period): one tick row, the status changes, the
        blackboard writes (and a wrist frame when due), kept in memory and written in one
        transaction at most `COMMIT_EVERY_S` of wall time apart (a crash loses at most that
        much; a live viewer lags by as much). `state`: the robot's state after the tick if
        the caller has it already (read here otherwise)."""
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
        self._rows["ticks"].append((self.trial, tick, now, sim_time, root, *sensors, self._q()))
        if self._since is None:
            self._since = [now] * len(self._nodes)
        statuses = [node.status for node in self._nodes]
        if statuses != self._last:  # most ticks change nothing: one comparison
            self._changes(tick, now, statuses, self._since)
        self._blackboard(tick, now)
        if robot is not None and self.frames_every and tick % self.frames_every == 0:
            self._frame(tick, robot.capture(FRAME_CAMERA).rgb)
        if time.monotonic() - self._committed >= COMMIT_EVERY_S:
            self.flush()

    def _q(self) -> float | None:
        """The Q estimate on the blackboard: the value of the first key that is `Q_KEY` or
        ends in `Q_SUFFIX`, looked for again only when the blackboard's keys changed."""
        storage = Blackboard.storage
        keys = tuple(storage)
        if keys != self._storage_keys:
            self._storage_keys = keys
            self._q_key = next((k for k in keys if k == Q_KEY or k.endswith(Q_SUFFIX)), None)
        q = None if self._q_key is None else storage[self._q_key]
        return float(q) if isinstance(q, int | float | np.floating) and math.isfinite(q) else None

    def _changes(self, tick: int, now: float, statuses: list[Status], since: list[float]) -> None:
        rows = self._rows["status_changes"]
        for i, (old, status) in enumerate(zip(self._last, statuses, strict=True)):
            if status is not old:
                node = self._nodes[i]
                path = self._paths[i]
                rows.append((self.trial, tick, now, path, old.name, status.name,
                             now - since[i], node.feedback_message))  # fmt: skip
                since[i] = now
        self._last = statuses

    def _blackboard(self, tick: int, now: float) -> None:
        stream = Blackboard.activity_stream
        if stream is None or not stream.data:  # disabled by someone, or nothing this tick
            return
        self._rows["blackboard"].extend(
            (
                self.trial,
                tick,
                now,
                a.key.lstrip("/"),
                a.client_name,
                summarise_value(a.current_value),
            )
            for a in stream.data
            if a.activity_type in _WRITES
        )
        stream.clear()

    def _node_keys(self) -> None:
        reads: dict[str, set[str]] = {}
        writes: dict[str, set[str]] = {}
        for key, meta in Blackboard.metadata.items():
            for access, ids in ((reads, meta.read), (writes, meta.write)):
                for cid in ids:
                    name = Blackboard.clients.get(cid)
                    if name is not None:
                        access.setdefault(name, set()).add(key.lstrip("/"))
        self._db.executemany(
            "UPDATE nodes SET reads=?, writes=? WHERE trial=? AND path=?",
            [
                (_json(sorted(reads.get(p, ()))), _json(sorted(writes.get(p, ()))), self.trial, p)
                for p in self._paths
                if p in reads or p in writes
            ],
        )

    def _frame(self, tick: int, rgb: np.ndarray) -> None:
        folder = self.path.parent / "frames"
        folder.mkdir(exist_ok=True)
        name = f"frames/{FRAME_CAMERA}-{self.trial:03d}-{tick:06d}.jpg"
        ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        if not ok:
            raise RuntimeError(f"could not encode the {FRAME_CAMERA} frame of tick {tick}")
        (self.path.parent / name).write_bytes(jpeg.tobytes())
        self._rows["frames"].append((self.trial, tick, FRAME_CAMERA, name))

    def flush(self) -> None:
        """Write the rows kept since the last commit and commit them (also when a run pauses:
        readers see every tick so far), with the nodes' key lists if leaves registered keys."""
        for table, rows in self._rows.items():
            if rows:
                self._db.executemany(_INSERTS[table], rows)
                rows.clear()
        seen = sum(len(m.read) + len(m.write) for m in Blackboard.metadata.values())
        if seen != self._keys_seen:  # a leaf registered a key: rewrite the nodes' key lists
            self._keys_seen = seen
            self._node_keys()
        self._db.commit()
        self._committed = time.monotonic()

    def close(self) -> None:
        self.flush()
        self._db.close()
        if self._own_stream:
            Blackboard.disable_activity_stream()


def _json(value: Any) -> str:
    return json.dumps(value, default=str, sort_keys=True)


def read_table(path: Path | str, table: str) -> list[dict[str, Any]]:
    """All rows of one trace table as dicts (for reports, tests and the viewer)."""
    tables = ("meta", "trials", "nodes", "ticks", "status_changes", "blackboard", "frames")
    if table not in tables:
        raise ValueError(f"no table {table!r} in a trace")
    db = sqlite3.connect(Path(path))
    db.row_factory = sqlite3.Row
    try:
        return [dict(r) for r in db.execute(f"SELECT * FROM {table}")]
    finally:
        db.close()
