"""A compiled tree as BehaviorTree.CPP 4 XML that Groot2 opens and edits.

One `<BehaviorTree>` for the tree and one per distinct included subtree (an include's
params were compiled into it, so two includes of one file with other params are two
trees: `insert`, `insert_2`); each include is a `<SubTree>` whose attributes are the
params it passed (BT.CPP puts them on the subtree's blackboard) and whose model records
the file in its `MetadataFields`. Nodes are BT.CPP's built-ins where `mapping.to_btcpp`
says they mean the same, else custom nodes under their Crux name; the `<TreeNodesModel>`
declares every registered leaf and each custom construct used, with their params and
ports (name, direction, type, default, description).
"""

from __future__ import annotations

import types
import typing
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from py_trees.behaviour import Behaviour
from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from behaviours.registry import Construct, Registry
from crux.btcpp.mapping import braced, encode, to_btcpp
from crux.compiler import CompiledTree

RESERVED = ("ID", "name")  # BT.CPP's own attributes (and every one starting with `_`)


class NotExportable(ValueError):
    """A tree that BT.CPP's XML cannot say (an attribute it reserves, two meanings of one)."""


# Leaves that answer a question in one tick (BT.CPP's Condition); the others are Actions.
CONDITIONS = frozenset({"check", "script_condition", "seated", "seat_height"})


@dataclass
class Node:
    """A tree node as export sees it: from a compiled tree or a trace's `nodes` table."""

    name: str
    type: str
    params: dict[str, Any]  # JSON-mode, defaults left out
    remaps: dict[str, str] = field(default_factory=dict)  # port -> key, remapped ones only
    children: list[Node] = field(default_factory=list)
    uid: int | None = None  # BT.CPP's node UID, in a .btlog's tree only
    path: str = ""


def from_compiled(tree: CompiledTree) -> Node:
    """The export view of a compiled tree (params as validated, remapped ports)."""

    def walk(b: Behaviour) -> Node:
        info = tree.info(b)
        config = info.config
        params = config.model_dump(mode="json", exclude_defaults=True) if config else {}
        remaps = {p.port.name: p.key for p in info.ports if p.remapped}
        kids = [walk(c) for c in b.children]
        return Node(info.path.rsplit("/", 1)[-1], info.type, params, remaps, kids, path=info.path)

    return walk(tree.root)


class Exporter:
    """Builds the XML document; `add_uid` writes each node's `uid` (a .btlog's header)."""

    def __init__(self, registry: Registry, add_uid: bool = False) -> None:
        self.registry = registry
        self.add_uid = add_uid
        self.trees: list[ET.Element] = []
        self.bodies: dict[str, tuple[str, str]] = {}  # body XML -> (ID, file)
        self.subtree_ports: dict[str, tuple[str, list[str]]] = {}  # ID -> (file, params)
        self.custom: set[str] = set()  # constructs written under their Crux name

    def document(self, root: Node, name: str, per_instance: bool = False) -> ET.Element:
        """`<root>` with the main tree first; `per_instance`: one `<BehaviorTree>` per include,
        with `_fullpath` (as BT.CPP writes a running tree), instead of one per distinct body."""
        self.per_instance = per_instance
        top = ET.Element("root", {"BTCPP_format": "4"})
        if not per_instance:
            top.set("main_tree_to_execute", name)
        main = ET.Element("BehaviorTree", {"ID": name})
        if per_instance:
            main.set("_fullpath", "")
        main.append(self.element(root))
        top.append(main)
        top.extend(self.trees)
        top.append(self.model())
        ET.indent(top, space="  ")
        return top

    def element(self, node: Node) -> ET.Element:
        if node.type == "subtree":
            return self._subtree(node)
        construct = self.registry.construct(node.type)
        mapped = to_btcpp(node.type, node.params)
        if mapped is None:
            tag, attrs = node.type, {k: encode(v) for k, v in node.params.items()}
            if construct is not None:
                self.custom.add(node.type)
        else:
            tag, attrs = mapped
        el = ET.Element(tag, {"name": node.name})
        self._uid(el, node)
        for key, value in attrs.items():
            el.set(key, value)
        for port, key in node.remaps.items():
            if port in attrs:
                raise NotExportable(f"{node.path}: port {port!r} is also a param of '{node.type}'")
            el.set(port, braced(key))
        el.extend(self.element(c) for c in node.children)
        return el

    def _uid(self, el: ET.Element, node: Node) -> None:
        if self.add_uid and node.uid is not None:
            el.set("_uid", str(node.uid))

    def _subtree(self, node: Node) -> ET.Element:
        file = str(node.params.get("file", ""))
        passed = node.params.get("params", {})
        body = self.element(node.children[0])
        stem = Path(file).stem or "subtree"
        if self.per_instance:
            tree_id = stem
            self._tree(tree_id, body, node.path)
        else:
            key = ET.tostring(body, encoding="unicode") + "\0" + file
            if key not in self.bodies:
                taken = {i for i, _f in self.bodies.values()}
                tree_id, n = stem, 1
                while tree_id in taken:
                    n += 1
                    tree_id = f"{stem}_{n}"
                self.bodies[key] = (tree_id, file)
                self._tree(tree_id, body, None)
            tree_id = self.bodies[key][0]
        self.subtree_ports.setdefault(tree_id, (file, list(passed)))
        el = ET.Element("SubTree", {"ID": tree_id, "name": node.name})
        if self.per_instance:
            el.set("_fullpath", node.path)
        self._uid(el, node)
        for key, value in passed.items():
            if key in RESERVED or key.startswith("_"):
                raise NotExportable(
                    f"{node.path}: the param {key!r} is an attribute BT.CPP reserves: rename it"
                )
            el.set(key, encode(value))
        return el

    def _tree(self, tree_id: str, body: ET.Element, fullpath: str | None) -> None:
        tree = ET.Element("BehaviorTree", {"ID": tree_id})
        if fullpath is not None:
            tree.set("_fullpath", fullpath)
        tree.append(body)
        self.trees.append(tree)

    def model(self) -> ET.Element:
        """`<TreeNodesModel>`: every leaf, the custom constructs used, the subtrees."""
        out = ET.Element("TreeNodesModel")
        entries: list[tuple[str, ET.Element]] = []
        for spec in self.registry:
            if isinstance(spec, Construct):
                if spec.name not in self.custom:
                    continue
                kind = "Decorator" if len(spec.slots) == 1 and spec.list_slot is None else "Control"
                el = ET.Element(kind, {"ID": spec.name})
                _fields(el, spec.config)
            else:
                kind = "Condition" if spec.name in CONDITIONS else "Action"
                el = ET.Element(kind, {"ID": spec.name})
                _fields(el, spec.config)
                for port in spec.cls.ports:
                    tag = "input_port" if port.direction == "input" else "output_port"
                    p = ET.SubElement(el, tag, {"name": port.name, "default": braced(port.key)})
                    p.text = port.description or None
            doc = spec.summary
            if doc:
                _metadata(el, {"description": doc})
            entries.append((spec.name, el))
        for tree_id, (file, names) in self.subtree_ports.items():
            el = ET.Element("SubTree", {"ID": tree_id})
            for name in names:
                ET.SubElement(el, "input_port", {"name": name})
            _metadata(el, {"file": file})
            entries.append((tree_id, el))
        out.extend(el for _n, el in sorted(entries, key=lambda e: e[0]))
        return out


def _metadata(el: ET.Element, fields: dict[str, str]) -> None:
    meta = ET.SubElement(el, "MetadataFields")
    for key, value in fields.items():
        ET.SubElement(meta, "Metadata", {key: value})


def _fields(el: ET.Element, config: type[BaseModel]) -> None:
    """An input port per param: its type, default and description."""
    for name, info in config.model_fields.items():
        attrs = {"name": name, "type": type_name(info.annotation)}
        default = info.get_default(call_default_factory=True)
        if default is not PydanticUndefined and default is not None:
            attrs["default"] = encode(_jsonable(default))
        port = ET.SubElement(el, "input_port", attrs)
        port.text = info.description or None


def _jsonable(value: Any) -> Any:
    return value.model_dump(mode="json") if isinstance(value, BaseModel) else value


def type_name(annotation: Any) -> str:
    """A param's type as BT.CPP names port types (C++): JSON for structured values."""
    simple = {bool: "bool", int: "int", float: "double", str: "std::string"}
    if annotation in simple:
        return simple[annotation]
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return type_name(typing.get_args(annotation)[0])
    if origin is Literal:
        return "std::string"
    if origin in (typing.Union, types.UnionType):
        names = {type_name(a) for a in typing.get_args(annotation) if a is not type(None)}
        return names.pop() if len(names) == 1 else "nlohmann::json"
    return "nlohmann::json"


def to_xml(root: ET.Element) -> str:
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def export_tree(tree: CompiledTree, registry: Registry) -> str:
    """The BT.CPP 4 XML of a compiled tree."""
    return to_xml(Exporter(registry).document(from_compiled(tree), tree.name))
