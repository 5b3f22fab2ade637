"""The viewer's JSON: one trial of a trace, whole or from a tick on (live polling).

Reads schema version 1 and whatever later tables exist (`blackboard`, `frames`; a `params`
column in `nodes`; extra sensor columns in `ticks` such as `q`): the page shows what it gets.
`video` names the trial's `crux eval --video` file beside the trace (one frame per tick),
null when there is none.
"""

from __future__ import annotations

import sqlite3
from dataclasses import asdict
from pathlib import Path
from typing import Any

from crux.viewer.summary import connect, origins, trials

TICKED_TABLES = ("ticks", "status_changes", "blackboard", "frames")  # rows carry a tick
VIDEO = "video-{:03d}.mp4"  # crux.evaluation.trial's name for trial N's video


def _tables(db: sqlite3.Connection) -> set[str]:
    return {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}


def _rows(db: sqlite3.Connection, sql: str, args: tuple[Any, ...]) -> list[dict[str, Any]]:
    return [dict(r) for r in db.execute(sql, args)]


def payload(trace: Path, trial: int | None = None, since: int = -1) -> dict[str, Any]:
    """Meta, the trial's nodes, rows with tick > `since`, and every failure so far.

    `trial` None is the first trial in the file. An empty dict before the writer has
    created the schema (a live run that has not ticked yet)."""
    if not trace.exists():
        return {}
    db = connect(trace)
    try:
        tables = _tables(db)
        if "nodes" not in tables:
            return {}
        present = trials(db)
        if not present:
            return {}
        trial = present[0] if trial is None else trial
        out: dict[str, Any] = {
            "meta": {r["key"]: r["value"] for r in db.execute("SELECT key, value FROM meta")},
            "trials": present,
            "trial": trial,
            "since": since,
            "nodes": _rows(db, "SELECT * FROM nodes WHERE trial=? ORDER BY ord", (trial,)),
            "video": video if (trace.parent / (video := VIDEO.format(trial))).is_file() else None,
        }
        for table in TICKED_TABLES:
            out[table] = (
                _rows(
                    db,
                    f"SELECT * FROM {table} WHERE trial=? AND tick>? ORDER BY rowid",
                    (trial, since),
                )
                if table in tables
                else []
            )
        changes = _rows(
            db,
            "SELECT tick, tree_time, path, new, feedback FROM status_changes "
            "WHERE trial=? AND new='FAILURE' ORDER BY rowid",
            (trial,),
        )
        out["failures"] = [asdict(f) for f in origins(changes)]
        return out
    finally:
        db.close()
