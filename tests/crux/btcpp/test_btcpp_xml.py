"""BehaviorTree.CPP 4 XML: every shipped tree exports and imports back to the same compiled
tree; BT.CPP-form fixtures (written here in the form of its samples) import to the nodes they
name and run; what does not map is refused at its line and column; hostile XML is refused."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from project import ROOT
from typer.testing import CliRunner

from behaviours.registry import load_registry
from crux.btcpp.export import export_tree
from crux.btcpp.import_ import import_file
from crux.btcpp.mapping import FROM
from crux.btcpp.safe_xml import XmlError, parse
from crux.cli import app
from crux.compiler import CompiledTree, compile_tree
from crux.problems import Problems
from crux.runner import Runner
from crux.task import load_task

REGISTRY = load_registry()
FIXTURES = Path(__file__).parent / "fixtures"
TASKS = {"fan_cover": "fan_cover", "lego_stack": "lego_stack", "peg_insert": "peg_in_hole"}
TASKS["shelf_stock"] = "shelf_stock"


def nodes(tree: CompiledTree) -> list[tuple[str, str, str, list[tuple[str, str]]]]:
    """Each node's path, type, full validated config and ports, in reading order."""
    out = []
    for node in tree.root.iterate():
        info = tree.info(node)
        config = info.config.model_dump(mode="json") if info.config is not None else None
        ports = sorted((b.port.name, b.key) for b in info.ports)
        out.append((info.path, info.type, json.dumps(config, sort_keys=True), ports))
    return out


def imported(xml: Path, folder: Path, out: str = "tree.yaml", main: str | None = None) -> Path:
    done = import_file(xml, REGISTRY, out, main)
    assert done.problems == [], "\n".join(map(str, done.problems))
    for rel, text in done.files.items():
        (folder / rel).parent.mkdir(parents=True, exist_ok=True)
        (folder / rel).write_text(text)
    return folder / out


@pytest.mark.parametrize("tree", sorted((ROOT / "trees").glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_tree_round_trips(tree: Path, tmp_path: Path) -> None:
    name = next((t for prefix, t in TASKS.items() if tree.stem.startswith(prefix)), None)
    task, task_file = None, ""
    if name is not None:
        task, task_file = load_task(name, Problems())
    original = compile_tree(tree, registry=REGISTRY, task=task, task_file=task_file)
    (tmp_path / "tree.xml").write_text(export_tree(original, REGISTRY))
    back = compile_tree(
        imported(tmp_path / "tree.xml", tmp_path), registry=REGISTRY, task=task, task_file=task_file
    )
    assert nodes(back) == nodes(original)  # node for node, param for param, includes' files too


def test_btcpp_built_ins_import_to_the_nodes_they_name_and_run(tmp_path: Path) -> None:
    tree = compile_tree(imported(FIXTURES / "constructs.xml", tmp_path), registry=REGISTRY)
    by_path = {path: (typ, json.loads(config)) for path, typ, config, _p in nodes(tree)}
    assert by_path["main/look"] == (
        "parallel",
        {"success": "one", "failure": 2, "decide": "each_child"},
    )
    assert by_path["main/all"][1]["failure"] == "all"
    assert by_path["main/retry"] == ("retry", {"attempts": "forever"})
    assert by_path["main/budget"] == ("timeout", {"seconds": 1.5})
    assert by_path["main/memo/settle"] == ("wait", {"seconds": 0.2})
    assert by_path["main/by_part"] == ("switch", {"variable": "part", "cases": ["brick", "peg", 7]})
    assert by_path["main/try"] == ("try_catch", {"catch_on_halt": True})
    assert by_path["main/once"] == ("run_once", {"then": "same"})
    assert by_path["main/pre"][1] == {
        "when": "!({attempts} < 3) && {part} == 'peg'",
        "otherwise": "success",
    }
    script = next(c for p, (t, c) in by_path.items() if t == "script")
    assert script["code"] == " {attempts} := 0; {part} := 'peg' "
    assert by_path["main/copy"] == ("script", {"code": "{copied} := {answer}"})
    assert by_path["main/precondition"][1]["when"] == "!({part} == 'peg')"  # _skipIf
    assert by_path["main/place"] == (
        "subtree",
        {"file": "subtrees/Place.yaml", "params": {"target": "base_plate", "settle": 0.3}},
    )
    assert by_path["main/place/place/check"][1]["equals"] == 42  # <Condition ID="check">
    # an include two folders down, its SubTree from a subtree: written beside it
    assert by_path["main/place/place/settle"][1]["file"] == "Settle.yaml"
    assert by_path["main/place/place/settle/wait"][1] == {"seconds": 0.1}
    assert (tmp_path / "subtrees" / "Settle.yaml").is_file()
    assert Runner(tree).run().outcome == "success"


def test_imported_fixture_round_trips_through_export(tmp_path: Path) -> None:
    first = compile_tree(imported(FIXTURES / "constructs.xml", tmp_path / "a"), registry=REGISTRY)
    (tmp_path / "again.xml").write_text(export_tree(first, REGISTRY))
    again = compile_tree(imported(tmp_path / "again.xml", tmp_path / "b"), registry=REGISTRY)
    assert nodes(again) == nodes(first)


def test_what_does_not_map_is_refused_at_its_line_and_column() -> None:
    done = import_file(FIXTURES / "refused.xml", REGISTRY, "tree.yaml")
    assert done.files == {}
    found = [(p.line, p.col, p.message.split(":")[0]) for p in done.problems]
    assert found == [
        (4, 7, "BT.CPP node 'SaySomething' has no Crux counterpart"),
        (5, 7, "RetryUntilSuccessful"),
        (8, 7, "Precondition"),
        (11, 7, "_while='ready' has no Crux counterpart"),
        (12, 7, "ScriptCondition"),
        (13, 7, "goal='{target}' remaps the subtree's entry 'goal' to 'target'"),
        (14, 7, "unknown port 'equal'"),
        (15, 7, "seconds='{delay}' reads the blackboard entry 'delay'"),
    ]
    assert "reads the blackboard entry {tries}" in done.problems[1].message
    assert "'?' (at character 7) has no Crux equivalent" in done.problems[4].message
    assert done.problems[6].hint == "did you mean 'equals'?"


def test_export_uses_built_ins_and_declares_every_other_node(tmp_path: Path) -> None:
    """Groot2 opens a file whose every custom node is in its TreeNodesModel."""
    task, task_file = load_task("lego_stack", Problems())
    tree = compile_tree(
        ROOT / "trees/lego_stack.yaml", registry=REGISTRY, task=task, task_file=task_file
    )
    root = parse(export_tree(tree, REGISTRY).encode())
    assert root.attrs == {"BTCPP_format": "4", "main_tree_to_execute": "lego_stack"}
    trees = [e for e in root.children if e.tag == "BehaviorTree"]
    assert [t.attrs["ID"] for t in trees] == [
        "lego_stack",
        "mppe_pick",
        "learned_insert",
        "press_from_above",
        "seat_probe",
    ]
    model = next(e for e in root.children if e.tag == "TreeNodesModel")
    declared = {e.attrs["ID"]: e for e in model.children}
    used: set[str] = set()
    stack = list(trees)
    while stack:
        el = stack.pop()
        stack += el.children
        if el.tag != "BehaviorTree":
            used.add(el.attrs["ID"] if el.tag == "SubTree" else el.tag)
    assert used - set(FROM) - set(declared) == set()
    assert {"RetryUntilSuccessful", "Fallback", "Sequence"} <= used
    assert declared["parallel"].tag == "Control"  # decide: after_all has no BT.CPP form
    assert {declared[c].tag for c in ("check", "seated", "seat_height")} == {"Condition"}
    assert {s.tag for s in declared["parallel"].children} >= {"input_port"}
    detect = declared["detect"]
    ports = {p.attrs["name"]: p for p in detect.children if p.tag.endswith("_port")}
    assert ports["pose"].tag == "output_port" and ports["object"].attrs["type"] == "std::string"
    meta = declared["mppe_pick"].children[-1].children[0].attrs
    assert meta == {"file": "subtrees/mppe_pick.yaml"}
    every_leaf = {s.name for s in REGISTRY if s.name not in {c.name for c in REGISTRY.constructs()}}
    assert every_leaf <= set(declared)


@pytest.mark.parametrize(
    ("text", "where", "says"),
    [
        (b'<!DOCTYPE r [<!ENTITY a "aaaa">]><root/>', (1, 13), "document type declaration"),
        (b"<root>" * 300, (1, 1201), "nested deeper than 200"),
        (b"<root><a></root>", (1, 12), "mismatched tag"),
        (b'<root><a code="x&y"/></root>', (1, 19), "write &amp; and &lt;"),
    ],
    ids=["entities", "depth", "syntax", "bare-ampersand"],
)
def test_hostile_or_broken_xml_is_refused(text: bytes, where: tuple[int, int], says: str) -> None:
    with pytest.raises(XmlError) as err:
        parse(text)
    assert (err.value.line, err.value.col) == where
    assert says in err.value.message


def test_cli_export_then_import_refuses_to_overwrite(tmp_path: Path) -> None:
    cli = CliRunner()
    xml = tmp_path / "demo.xml"
    done = cli.invoke(app, ["export", "bt-xml", str(ROOT / "trees/demo.yaml"), "-o", str(xml)])
    assert done.exit_code == 0, done.output
    back = tmp_path / "back" / "demo.yaml"
    assert cli.invoke(app, ["import", "bt-xml", str(xml), "-o", str(back)]).exit_code == 0
    assert (back.parent / "subtrees" / "insert.yaml").is_file()
    again = cli.invoke(app, ["import", "bt-xml", str(xml), "-o", str(back)])
    assert again.exit_code == 2 and "give --force" in again.output
    (tmp_path / "sub.yaml").write_text("params: {name: {}}\nroot: succeed\n")
    (tmp_path / "top.yaml").write_text("root: {subtree: {file: sub.yaml, params: {name: x}}}\n")
    reserved = cli.invoke(app, ["export", "bt-xml", str(tmp_path / "top.yaml")])
    assert reserved.exit_code == 2 and "the param 'name' is an attribute BT.CPP" in reserved.output
    refused = cli.invoke(app, ["import", "bt-xml", str(FIXTURES / "refused.xml")])
    assert (
        refused.exit_code == 2 and "refused.xml:4:7: BT.CPP node 'SaySomething'" in refused.output
    )
    assert not (FIXTURES / "refused.yaml").exists()


def test_several_trees_need_a_main_and_one_subtree_is_one_file(tmp_path: Path) -> None:
    xml = tmp_path / "two.xml"
    text = (FIXTURES / "two_instances.xml").read_text()
    xml.write_text(text)
    (where,) = import_file(xml, REGISTRY, "t.yaml").problems
    assert (where.line, where.message) == (4, "2 <BehaviorTree>s and no main_tree_to_execute")
    assert where.hint == "name the main tree: crux import bt-xml FILE --main ID"
    (ref,) = import_file(xml, REGISTRY, "t.yaml", main="Main").problems
    assert (ref.line, ref.col) == (9, 7) and "Crux reads ${...} in a value" in ref.message
    xml.write_text(text.replace(" ${price}", ""))
    tree = compile_tree(imported(xml, tmp_path, "t.yaml", main="Main"), registry=REGISTRY)
    paths = [p for p, _t, _c, _p in nodes(tree)]
    assert "sequence/FirstSubtree/SleepSequence/wait" in paths
    assert "sequence/SecondSubtree/SleepSequence/wait" in paths
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*.yaml")) == [
        "subtrees/Settle.yaml",
        "t.yaml",
    ]
