"""Groot2's replay file, `.btlog`, from one trial of a Crux trace (`trace.sqlite`).

The format is BehaviorTree.CPP 4's FileLogger2 (`bt_file_logger_v2.h/.cpp`): the text
`BTCPP4-FileLogger2`, a protocol byte (1), the tree's XML length as a little-endian int32,
the XML (every node with its `_uid`, one `<BehaviorTree>` per subtree instance with its
`_fullpath`), the first timestamp in microseconds as an int64, then one 9-byte transition
per status change: the microseconds since the first timestamp in 6 bytes, the node's uid
(uint16), its new status (uint8: 0 IDLE, 1 RUNNING, 2 SUCCESS, 3 FAILURE).

The tree comes from the trace's `nodes` table alone (types and params as recorded), so a
trace replays without its tree file. Times are tree time: the first timestamp is 0 (the
trace records no wall clock), and a transition is stamped with its tick's tree time. The
trace samples statuses once per tick (docs/trace.md): a node that started and finished in
one tick shows one transition, IDLE -> SUCCESS, where BT.CPP would log RUNNING between.
"""

from __future__ import annotations

import json
import sqlite3
import struct
from dataclasses import dataclass
from pathlib import Path

from behaviours.registry import Registry
from crux.btcpp.export import Exporter, Node, to_xml

MAGIC = b"BTCPP4-FileLogger2"
PROTOCOL = 1
STATUS = {"INVALID": 0, "RUNNING": 1, "SUCCESS": 2, "FAILURE": 3}  # BT.CPP's NodeStatus
MAX_UID = 0xFFFF


@dataclass(frozen=True)
class Transition:
    usec: int  # since the first timestamp
    uid: int
    status: int


class NoTrial(ValueError):
    """The trace has no such trial (or no nodes for it)."""


def tree_of(db: sqlite3.Connection, trial: int) -> tuple[Node, dict[str, int]]:
    """The trial's tree from `nodes` (uids in reading order, from 1 as BT.CPP's) and each
    path's uid."""
    rows = db.execute(
        "SELECT path, type, params FROM nodes WHERE trial = ? ORDER BY ord", (trial,)
    ).fetchall()
    if not rows:
        raise NoTrial(f"no trial {trial} in the trace")
    if len(rows) > MAX_UID:
        raise ValueError(f"{len(rows)} nodes: a .btlog numbers at most {MAX_UID}")
    by_path: dict[str, Node] = {}
    root: Node | None = None
    for uid, (path, typ, params) in enumerate(rows, 1):
        name = path.rsplit("/", 1)[-1]
        node = Node(name, typ, json.loads(params) if params else {}, uid=uid, path=path)
        by_path[path] = node
        parent = by_path.get(path.rsplit("/", 1)[0]) if "/" in path else None
        if parent is not None:
            parent.children.append(node)
        elif root is None:
            root = node
    assert root is not None
    return root, {p: n.uid for p, n in by_path.items() if n.uid is not None}


def write_btlog(trace: Path, trial: int, out: Path, registry: Registry) -> int:
    """Write `out` for `trial` of `trace`; the number of transitions written."""
    db = sqlite3.connect(f"file:{trace}?mode=ro", uri=True)
    try:
        root, uids = tree_of(db, trial)
        meta = dict(db.execute("SELECT key, value FROM meta").fetchall())
        changes = db.execute(
            "SELECT tree_time, path, new FROM status_changes WHERE trial = ? ORDER BY tick, rowid",
            (trial,),
        ).fetchall()
    finally:
        db.close()
    name = Path(meta.get("tree", "")).stem or "tree"
    xml = to_xml(Exporter(registry, add_uid=True).document(root, name, per_instance=True))
    data = xml.encode()
    parts = [MAGIC, bytes([PROTOCOL]), struct.pack("<i", len(data)), data, struct.pack("<q", 0)]
    for tree_time, path, new in changes:
        usec = max(0, round(tree_time * 1e6))
        parts.append(struct.pack("<Q", usec)[:6] + struct.pack("<HB", uids[path], STATUS[new]))
    out.write_bytes(b"".join(parts))
    return len(changes)


def read_btlog(data: bytes) -> tuple[str, int, list[Transition]]:
    """(XML, first timestamp, transitions) of a .btlog, per the format above; ValueError
    when `data` is not one."""
    if not data.startswith(MAGIC) or len(data) < len(MAGIC) + 5:
        raise ValueError("not a BTCPP4-FileLogger2 file")
    at = len(MAGIC)
    if data[at] != PROTOCOL:
        raise ValueError(f"protocol {data[at]}, not {PROTOCOL}")
    (size,) = struct.unpack_from("<i", data, at + 1)
    at += 5
    xml = data[at : at + size].decode()
    at += size
    (first,) = struct.unpack_from("<q", data, at)
    at += 8
    if (len(data) - at) % 9:
        raise ValueError(f"{len(data) - at} bytes of transitions, not a multiple of 9")
    found = []
    for i in range(at, len(data), 9):
        usec = int.from_bytes(data[i : i + 6], "little")
        uid, status = struct.unpack_from("<HB", data, i + 6)
        found.append(Transition(usec, uid, status))
    return xml, first, found
