"""The whole of an evaluation for the viewer and `crux trace diff`: one entry per trial and
per-node failure counts, and the comparison of two evaluations over their common seeds.

The rows come from `results.json` (or, while the evaluation runs or after a crash, from
`trials.jsonl`), so an untraced run has a campaign too. `trace.sqlite`, when there, adds the
tree as compiled (every node, not only those that failed), the tick of each trial's failure
(where its replay opens) and how many trials each node failed in at all, recovered or not.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

from crux.evaluation.campaign import SETTINGS_FILE, TRIALS_FILE
from crux.viewer.summary import connect, origins

RESULTS_FILE = "results.json"
TRACE_FILE = "trace.sqlite"


class NotARun(ValueError):
    """A folder that holds no evaluation (no results.json, no trials.jsonl)."""


class NotComparable(ValueError):
    """Two evaluations that cannot be compared trial by trial (no seed in common)."""


def is_run(folder: Path) -> bool:
    """An evaluation run folder: what `crux eval` writes (results.json, or trials.jsonl)."""
    return folder.is_dir() and any((folder / f).is_file() for f in (RESULTS_FILE, TRIALS_FILE))


def result_of(row: dict[str, Any]) -> str:
    """Ground truth in one word: success, partial, or fail."""
    return "success" if row["success"] else "partial" if row["partial"] else "fail"


def _rows(run: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The run's settings document and its rows in index order."""
    results = run / RESULTS_FILE
    if results.is_file():
        doc = json.loads(results.read_text())
        return doc, doc["rows"]
    if not (run / TRIALS_FILE).is_file():
        raise NotARun(f"{run}: not an evaluation run folder (no {RESULTS_FILE} or {TRIALS_FILE})")
    by_index: dict[int, dict[str, Any]] = {}
    for line in (run / TRIALS_FILE).read_text().splitlines():
        try:
            row = json.loads(line)["row"]
        except (json.JSONDecodeError, KeyError, TypeError):
            continue  # the line a crash cut short
        by_index[row["index"]] = row
    settings = run / SETTINGS_FILE
    base = json.loads(settings.read_text()).get("base", {}) if settings.is_file() else {}
    doc = {"tree": base.get("tree"), "task": base.get("task"), "trials": len(by_index)}
    return doc, [by_index[i] for i in sorted(by_index)]


def _from_trace(trace: Path) -> tuple[list[dict[str, Any]], dict[int, list[dict[str, Any]]]]:
    """The compiled tree (the first trial's nodes) and each trial's originating failures."""
    db = connect(trace)
    try:
        first = db.execute("SELECT MIN(trial) FROM nodes").fetchone()[0]
        nodes = [
            dict(r)
            for r in db.execute(
                "SELECT path, type, depth FROM nodes WHERE trial=? ORDER BY ord", (first,)
            )
        ]
        changes: dict[int, list[dict[str, Any]]] = {}
        for r in db.execute(
            "SELECT trial, tick, tree_time, path, new, feedback FROM status_changes "
            "WHERE new='FAILURE' ORDER BY rowid"
        ):
            changes.setdefault(r["trial"], []).append(dict(r))
        last = dict(db.execute("SELECT trial, MAX(tick) FROM ticks GROUP BY trial").fetchall())
    finally:
        db.close()
    failures = {t: [vars(f) for f in origins(c)] for t, c in changes.items()}
    for trial, tick in last.items():  # the replay of a trial with no failure opens at its end
        failures.setdefault(trial, [])
        failures[trial].append({"path": None, "tick": tick})
    return nodes, failures


def _ancestors(paths: set[str]) -> list[dict[str, Any]]:
    """Without a trace, the tree is what the rows name: the failing nodes and their parents."""
    every = {p[:i] for p in paths for i in [len(p), *(k for k, c in enumerate(p) if c == "/")]}
    return [{"path": p, "type": "", "depth": p.count("/")} for p in sorted(every)]


def campaign(run: Path) -> dict[str, Any]:
    """`/api/campaign`: the run's settings, one entry per trial, per-node failure counts."""
    doc, rows = _rows(run)
    trace = run / TRACE_FILE
    traced = trace.is_file()
    nodes, failures = _from_trace(trace) if traced else ([], {})
    trials = []
    for row in rows:
        mine = failures.get(row["index"])
        at = None
        if mine is not None:  # the failing node's last failure, else the trial's last tick
            hits = [f for f in mine if f["path"] == row["failed_node"]] or [mine[-1]]
            at = hits[-1]["tick"]
        trials.append(
            {
                "index": row["index"],
                "seed": row["seed"],
                "outcome": row["outcome"],
                "result": result_of(row),
                "failed_node": row["failed_node"],
                "failure_reason": row["failure_reason"],
                "cycle_time_s": row["cycle_time_s"],
                "max_force_n": row["max_force_n"],
                "ticks": row["ticks"],
                "replay_tick": at,  # None: this trial is not in the trace
            }
        )
    failed = Counter(r["failed_node"] for r in rows if r["failed_node"] and not r["success"])
    anywhere = Counter(
        path
        for fs in failures.values()
        for path in {f["path"] for f in fs if f["path"] is not None}
    )
    if not nodes:
        nodes = _ancestors(set(failed))
    return {
        "run": str(run),
        "tree": doc.get("tree"),
        "task": doc.get("task"),
        "noise": doc.get("noise"),
        "traced": traced,
        "trials": trials,
        "nodes": [
            {**n, "failures": failed.get(n["path"], 0), "failed_in": anywhere.get(n["path"], 0)}
            for n in nodes
        ],
    }


def compare(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """Two campaigns side by side: per-node failure counts (union of both trees) and the
    common seeds whose result or tree outcome differs. Raises NotComparable when the runs
    share no seed (different --seed ranges: no trial of one is a rerun of the other)."""
    by_seed_a = {t["seed"]: t for t in a["trials"]}
    by_seed_b = {t["seed"]: t for t in b["trials"]}
    common = sorted(by_seed_a.keys() & by_seed_b.keys())
    if not common:
        raise NotComparable(
            f"{a['run']} and {b['run']} have no seed in common "
            f"({_span(by_seed_a)} against {_span(by_seed_b)}): evaluate both with the same --seed"
        )
    counts: dict[str, dict[str, Any]] = {}
    for side, camp in (("a", a), ("b", b)):
        for n in camp["nodes"]:
            entry = counts.setdefault(n["path"], {"path": n["path"], "a": 0, "b": 0})
            entry[side] = n["failures"]
    flipped = []
    for seed in common:
        ta, tb = by_seed_a[seed], by_seed_b[seed]
        if (ta["result"], ta["outcome"]) != (tb["result"], tb["outcome"]):
            flipped.append({"seed": seed, "a": ta, "b": tb})
    return {
        "a": {k: a[k] for k in ("run", "tree", "task", "noise", "traced")},
        "b": {k: b[k] for k in ("run", "tree", "task", "noise", "traced")},
        "common_seeds": len(common),
        "trials": {"a": len(a["trials"]), "b": len(b["trials"])},  # what `nodes` counts over
        "success": {
            "a": sum(by_seed_a[s]["result"] == "success" for s in common),
            "b": sum(by_seed_b[s]["result"] == "success" for s in common),
        },
        "nodes": sorted(
            (n for n in counts.values() if n["a"] or n["b"]),
            key=lambda n: (-abs(n["b"] - n["a"]), n["path"]),
        ),
        "flipped": flipped,
    }


def _span(by_seed: dict[int, Any]) -> str:
    return f"seeds {min(by_seed)}-{max(by_seed)}" if by_seed else "no trials"
