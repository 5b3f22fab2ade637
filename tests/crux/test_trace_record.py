"""Trace schema 2 in the simulated cell: node params, blackboard writes with their writer,
the keys each node reads and writes, Q values per tick and wrist frames referenced by tick.

Expected values come from the tree below (which leaf writes what, in which tick).
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import py_trees
import pytest

from behaviours.context import RunContext
from crux.compiler import compile_tree
from crux.problems import Problems
from crux.runner import Runner
from crux.sim_cell import make_sim_robot
from crux.task import load_task
from crux.trace import SCHEMA_VERSION, TraceWriter, read_table, summarise_value

FRAMES_EVERY = 4
TREE = """\
tree: q_job
root:
  sequence:
    name: job
    children:
      - running: {name: settle, ticks: 6}
      - set: {name: judge, key: q_value, value: 0.75}
      - check: {name: confident, key: q_value, equals: 0.75}
      - running: {name: hold, ticks: 5}
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[dict], int]:
    folder = tmp_path_factory.mktemp("sim_run")
    (folder / "tree.yaml").write_text(TREE)
    spec, _ = load_task("lego_stack", Problems())
    assert spec is not None
    robot = make_sim_robot(dict(spec), 0)
    context = RunContext(robot=robot, task=dict(spec))
    runner = Runner(compile_tree(folder / "tree.yaml", context=context))
    writer = TraceWriter(
        folder / "trace.sqlite", runner, meta={"tree": "q_job"}, frames_every=FRAMES_EVERY
    )
    runner.on_tick = writer.record
    result = runner.run()
    writer.close()
    assert result.outcome == "success"
    height = robot.capture("wrist").rgb.shape[0]
    return writer.path, read_table(writer.path, "ticks"), height


def test_schema_version_and_node_params(run: tuple[Path, list[dict], int]) -> None:
    trace, _, _ = run
    meta = {r["key"]: r["value"] for r in read_table(trace, "meta")}
    assert meta["schema_version"] == str(SCHEMA_VERSION) == "2"
    nodes = {n["path"]: n for n in read_table(trace, "nodes")}
    assert json.loads(nodes["job/settle"]["params"])["ticks"] == 6
    assert json.loads(nodes["job/judge"]["params"]) == {"key": "q_value", "value": 0.75}
    assert json.loads(nodes["job/judge"]["writes"]) == ["q_value"]
    assert json.loads(nodes["job/confident"]["reads"]) == ["q_value"]
    assert nodes["job/hold"]["reads"] is None  # touched no key


def test_blackboard_write_and_q_column(run: tuple[Path, list[dict], int]) -> None:
    trace, ticks, _ = run
    writes = read_table(trace, "blackboard")
    # settle is RUNNING for 6 ticks and succeeds in tick 6, where judge runs at once
    assert [(w["tick"], w["key"], w["writer"], w["value"]) for w in writes] == [
        (6, "q_value", "job/judge", "0.75")
    ]
    q = [t["q"] for t in ticks]
    assert q[:6] == [None] * 6 and set(q[6:]) == {0.75}
    assert all(t["fz"] is not None for t in ticks)  # the robot's sensor columns are filled


def test_wrist_frames_referenced_by_tick(run: tuple[Path, list[dict], int]) -> None:
    trace, ticks, height = run
    frames = read_table(trace, "frames")
    assert [f["tick"] for f in frames] == list(range(0, len(ticks), FRAMES_EVERY))
    for f in frames:
        image = cv2.imread(str(trace.parent / f["file"]))
        assert image is not None and image.shape[0] == height and f["camera"] == "wrist"
    first, last = (cv2.imread(str(trace.parent / f["file"])) for f in (frames[0], frames[-1]))
    assert first.std() > 5  # a real rendered view, not a blank image


def test_q_from_the_learned_insert_key(tmp_path: Path) -> None:
    """behaviours.learned writes /learned/<object>/q, NaN while it has no estimate."""
    (tmp_path / "tree.yaml").write_text(
        "tree: learned_q\nroot:\n  sequence:\n    children:\n"
        "      - running: {ticks: 2}\n"
        "      - set: {key: learned/brick/q, value: 0.5}\n"
        "      - running: {ticks: 2}\n"
    )
    runner = Runner(compile_tree(tmp_path / "tree.yaml", context=RunContext()))
    # what the learned insert writes before its first estimate (a tree may not write NaN)
    py_trees.blackboard.Blackboard.set("/learned/brick/q", float("nan"))
    writer = TraceWriter(tmp_path / "trace.sqlite", runner)
    runner.on_tick = writer.record
    runner.run()
    writer.close()
    # NaN in ticks 0-1, 0.5 from tick 2 (the second running ends there and the set runs)
    assert [t["q"] for t in read_table(writer.path, "ticks")] == [None, None, 0.5, 0.5, 0.5]


def test_value_summaries_are_short() -> None:
    text = summarise_value(np.arange(100, dtype=np.float32).reshape(10, 10))
    assert text.startswith("array(10, 10) float32 [0., 1., 2., 3., 4., 5.]")
    assert len(summarise_value("x" * 1000)) == 200
