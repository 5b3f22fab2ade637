"""`crux trace export RUN --format btlog`: the file parses back per BT.CPP 4's FileLogger2
format, its XML names every node of the trace with its uid, and its transitions are the
trace's status changes, in order, at tree time."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from behaviours.context import RunContext
from crux.btcpp.btlog import MAGIC, read_btlog
from crux.btcpp.safe_xml import Element, parse
from crux.cli import app
from crux.compiler import compile_tree
from crux.runner import Runner
from crux.trace import TraceWriter, read_table

TREE = """\
tree: job
root:
  sequence:
    name: main
    children:
      - retry:
          attempts: 3
          child:
            sequence:
              - running: {name: try, ticks: 1}
              - script: {code: "{n} := 1"}
      - subtree: {name: place, file: place.yaml, params: {settle: 0.2}}
"""
PLACE = """\
tree: place
params:
  settle: {default: 0.1}
root:
  sequence:
    name: steps
    children:
      - wait: {seconds: "${params.settle}"}
      - set: {key: placed, value: true}
"""


def test_a_trial_exports_to_a_btlog_groot2_replays(tmp_path: Path) -> None:
    (tmp_path / "job.yaml").write_text(TREE)
    (tmp_path / "place.yaml").write_text(PLACE)
    runner = Runner(compile_tree(tmp_path / "job.yaml", context=RunContext()))
    writer = TraceWriter(tmp_path / "trace.sqlite", runner, meta={"tree": "job.yaml"})
    runner.on_tick = writer.record
    runner.run()
    writer.close()
    out = tmp_path / "job.btlog"
    done = CliRunner().invoke(app, ["trace", "export", str(tmp_path), "-o", str(out)])
    assert done.exit_code == 0, done.output
    data = out.read_bytes()
    assert data.startswith(MAGIC + b"\x01")
    xml, first, transitions = read_btlog(data)
    assert first == 0
    root = parse(xml.encode())
    trees = [e for e in root.children if e.tag == "BehaviorTree"]
    assert [(t.attrs["ID"], t.attrs["_fullpath"]) for t in trees] == [
        ("job", ""),
        ("place", "main/place"),
    ]
    uids: dict[int, Element] = {}
    stack = list(trees)
    while stack:
        el = stack.pop()
        stack += el.children
        if "_uid" in el.attrs:
            uids[int(el.attrs["_uid"])] = el
    rows = read_table(tmp_path / "trace.sqlite", "nodes")
    assert sorted(uids) == list(range(1, len(rows) + 1))
    by_uid = {r["ord"] + 1: r["path"] for r in rows}
    assert uids[1].tag == "Sequence" and uids[1].attrs["name"] == "main"
    assert {uids[u].tag for u in uids} >= {"RetryUntilSuccessful", "SubTree", "Sleep"}
    changes = read_table(tmp_path / "trace.sqlite", "status_changes")
    status = {"INVALID": 0, "RUNNING": 1, "SUCCESS": 2, "FAILURE": 3}
    assert [(by_uid[t.uid], t.status, t.usec) for t in transitions] == [
        (c["path"], status[c["new"]], round(c["tree_time"] * 1e6)) for c in changes
    ]
    assert [t.usec for t in transitions] == sorted(t.usec for t in transitions)
    wrong = CliRunner().invoke(app, ["trace", "export", str(tmp_path), "-o", "x.log"])
    assert wrong.exit_code == 2 and "*.btlog" in wrong.output


def test_export_names_a_file_that_is_no_trace_and_makes_the_output_folder(
    tmp_path: Path,
) -> None:
    (tmp_path / "job.yaml").write_text(PLACE)
    runner = Runner(compile_tree(tmp_path / "job.yaml", context=RunContext()))
    writer = TraceWriter(tmp_path / "trace.sqlite", runner, meta={"tree": "job.yaml"})
    runner.on_tick = writer.record
    runner.run()
    writer.close()
    out = tmp_path / "logs" / "new" / "job.btlog"
    done = CliRunner().invoke(app, ["trace", "export", str(tmp_path), "-o", str(out)])
    assert done.exit_code == 0, done.output
    assert out.read_bytes().startswith(MAGIC)
    report = tmp_path / "job.yaml"  # a run folder's other files: report.md, results.json
    for command in (["export", str(report), "-o", str(out)], ["summary", str(report)]):
        wrong = CliRunner().invoke(app, ["trace", *command])
        assert wrong.exit_code == 2, wrong.output  # a traceback exits 1
        assert "not a trace (no SQLite file)" in wrong.output
