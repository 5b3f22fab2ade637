"""BehaviorTree.CPP 4 XML back into Crux tree files, every refusal at its file:line:col.

The main tree (`main_tree_to_execute`, or the only `<BehaviorTree>`) becomes the tree file;
each `<SubTree ID=X>` it reaches becomes an include of a file of its own, at the path its
model's `file` metadata names (as `crux export bt-xml` writes it) or `subtrees/X.yaml`.
Built-ins map through `crux.btcpp.mapping`; a custom node maps when a registered leaf or a
construct has its ID, its attributes read as params (typed by the config) or, for a leaf's
ports, as remappings (`{key}`). BT.CPP's `_failureIf`, `_successIf` and `_skipIf` become
`precondition`s around the node. What has no counterpart is a problem, and nothing is
written while there is one.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from behaviours.conditions import parse_condition, parse_script
from behaviours.registry import Child, Children, Construct, LeafSpec, Registry
from crux.btcpp.mapping import (
    FROM,
    PORTS,
    NotMapped,
    check_script,
    decode,
    field_accepts,
    script_from_btcpp,
    unbraced,
)
from crux.btcpp.safe_xml import Element, XmlError, parse
from crux.problems import Problem, did_you_mean

GENERIC = ("Action", "Condition", "Control", "Decorator")  # <Action ID="X"> is <X>
PRE = ("_failureIf", "_successIf", "_skipIf")  # BT.CPP checks them in this order
POST = ("_while", "_onSuccess", "_onFailure", "_onHalted", "_post")
FALLBACKS = ("fallback", "reactive_fallback")
NAME_CHARS = re.compile(r"[^A-Za-z0-9_.-]")
Yaml = dict[str, Any] | str


@dataclass
class Imported:
    """The tree files an import writes: path relative to the output's folder -> YAML."""

    files: dict[str, str] = field(default_factory=dict)
    problems: list[Problem] = field(default_factory=list)


class Importer:
    def __init__(self, registry: Registry, real: Path, shown: str) -> None:
        self.registry = registry
        self.file = shown  # the file of the element being read, as messages show it
        self.top = real.resolve().parent  # includes stay inside it
        self.problems: list[Problem] = []
        self.trees: dict[str, tuple[str, Element]] = {}  # ID -> (file shown, element)
        self.read: list[Path] = [real.resolve()]
        self.meta_files: dict[str, str] = {}  # subtree ID -> `file` from its model
        self.written: dict[str, dict[str, Any]] = {}  # path -> tree document
        self.where: dict[tuple[str, str], str] = {}  # (ID, includer's folder) -> path
        self.stack: list[str] = []
        self.ports: dict[str, list[str]] = {}  # subtree path -> the params passed to it
        self.refused: set[str] = set()  # the params of the node being read already reported

    def problem(self, el: Element, message: str, path: str = "", hint: str = "") -> None:
        self.problems.append(Problem(self.file, el.line, el.col, message, path, hint))

    def run(self, root: Element, out_name: str, main: str | None = None) -> Imported:
        """The files for the tree `main` (default: the root's main_tree_to_execute, or the
        only tree)."""
        if not self._collect(root, self.read[0]):
            return Imported({}, self.problems)
        main = main or root.attrs.get("main_tree_to_execute")
        if main is None:
            if len(self.trees) != 1:
                self.problem(
                    root,
                    f"{len(self.trees)} <BehaviorTree>s and no main_tree_to_execute",
                    hint="name the main tree: crux import bt-xml FILE --main ID",
                )
                return Imported({}, self.problems)
            main = next(iter(self.trees))
        if main not in self.trees:
            self.problem(
                root,
                f"the main tree {main!r} is no <BehaviorTree>",
                hint=did_you_mean(main, list(self.trees)),
            )
            return Imported({}, self.problems)
        body = self._body(main, ".")
        doc: dict[str, Any] = {"tree": _name(main) or "imported"}
        if body is not None:
            doc["root"] = body
        self.written = {out_name: doc, **self.written}
        for path, names in self.ports.items():
            self.written[path]["params"] = {
                n: {"description": "a BT.CPP SubTree port"} for n in names
            }
            self.written[path] = _params_first(self.written[path])
        if self.problems:
            return Imported({}, self.problems)
        files = {
            p: yaml.safe_dump(d, sort_keys=False, width=100, default_flow_style=None)
            for p, d in self.written.items()
        }
        return Imported(files, [])

    def _collect(self, root: Element, real: Path) -> bool:
        """The trees and models of one file and of the files it includes; False when the
        file is no BT.CPP 4 XML."""
        if root.tag != "root":
            self.problem(root, f"the root element is <{root.tag}>, BT.CPP's is <root>")
            return False
        fmt = root.attrs.get("BTCPP_format", "4")  # BT.CPP 4 only warns when it is missing
        if fmt != "4":
            self.problem(
                root,
                f"BTCPP_format={fmt!r}: only BehaviorTree.CPP 4 XML is read",
                hint="convert it with BT.CPP 4's script for version 3 files",
            )
            return False
        for el in root.children:
            if el.tag == "BehaviorTree":
                tree_id = el.attrs.get("ID", "")
                if tree_id in self.trees:
                    self.problem(el, f"a second <BehaviorTree ID={tree_id!r}>")
                self.trees[tree_id] = (self.file, el)
            elif el.tag == "TreeNodesModel":
                self._model(el)
            elif el.tag == "include":
                self._include(el, real)
            else:
                self.problem(el, f"<{el.tag}> is no part of a BT.CPP 4 <root>")
        return True

    def _include(self, el: Element, real: Path) -> None:
        """Read an `<include path=...>`: relative to its file, inside the first file's
        folder, an .xml file, read once."""
        text = el.attrs.get("path", "")
        target = (real.parent / text).resolve()
        why = ""
        if "ros_pkg" in el.attrs:
            why = "a ROS package path is not looked up"
        elif Path(text).is_absolute() or not target.is_relative_to(self.top):
            why = f"it leaves {self.top}"
        elif target.suffix != ".xml":
            why = "an include reads .xml files only"
        elif target in self.read:
            return  # BT.CPP reads a file once too
        elif not target.is_file():
            why = "no such file"
        if why:
            self.problem(el, f"<include path={text!r}>: {why}")
            return
        self.read.append(target)
        shown, self.file = self.file, str(Path(self.file).parent / text)
        try:
            self._collect(parse(target.read_bytes()), target)
        except XmlError as err:
            self.problems.append(Problem(self.file, err.line, err.col, err.message))
        finally:
            self.file = shown

    def _model(self, model: Element) -> None:
        for el in model.children:
            if el.tag != "SubTree":
                continue
            for meta in (m for f in el.children if f.tag == "MetadataFields" for m in f.children):
                if "file" in meta.attrs:
                    self.meta_files[el.attrs.get("ID", "")] = meta.attrs["file"]

    def _body(self, tree_id: str, folder: str) -> Yaml | None:
        shown, self.file = self.file, self.trees[tree_id][0]
        tree = self.trees[tree_id][1]
        nodes = [c for c in tree.children if c.tag != "MetadataFields"]
        body = None
        if len(nodes) != 1:
            self.problem(tree, f"<BehaviorTree ID={tree_id!r}> holds {len(nodes)} nodes, not one")
        else:
            self.stack.append(tree_id)
            body = self.node(nodes[0], "", tree_id, folder)
            self.stack.pop()
        self.file = shown
        return body

    def node(self, el: Element, parent: str, path: str, folder: str) -> Yaml | None:
        """The YAML node of `el` (None after a problem); `parent` is its parent's type."""
        attrs = dict(el.attrs)
        node_id = el.tag
        if el.tag in (*GENERIC, "SubTree"):
            node_id = attrs.pop("ID", "")
            if not node_id:
                self.problem(el, f"<{el.tag}> without an ID", path)
                return None
        name = attrs.pop("name", None)
        here = f"{path}/{name or node_id}"
        for key in POST:
            if key in attrs:
                self.problem(
                    el,
                    f"{key}={attrs.pop(key)!r} has no Crux counterpart",
                    here,
                    "a guard for _while; a script after the node in a sequence for the others",
                )
        pre = [(k, attrs.pop(k)) for k in PRE if k in attrs]
        # BT.CPP keeps other `_` attributes for the node's own code (`_uid`, `_fullpath`,
        # `_autoremap`: Crux's one blackboard is what autoremap gives): no port, no param
        attrs = {k: v for k, v in attrs.items() if not k.startswith("_")}
        if el.tag == "SubTree":
            typ, fields = self._subtree(el, node_id, attrs, here, folder)
        else:
            typ, fields = self._typed(el, node_id, attrs, here, folder)
        if typ is None:
            return None
        if name is not None:
            fields = {"name": _name(name), **fields}
        node: Yaml = {typ: fields} if fields else typ
        for key, text in reversed(pre):
            node = self._pre(el, key, text, node, parent, here)
        return node

    def _pre(self, el: Element, key: str, text: str, node: Yaml, parent: str, at: str) -> Yaml:
        try:
            code = script_from_btcpp(text)
            check_script(code, parse_condition)
        except NotMapped as err:
            self.problem(el, f"{key}: {err.message}", at, err.hint)
            return node
        otherwise = {"_failureIf": "failure", "_successIf": "success"}.get(key)
        if otherwise is None:  # _skipIf: the status that lets the parent go on
            otherwise = "failure" if parent in FALLBACKS else "success"
        return {"precondition": {"when": f"!({code})", "otherwise": otherwise, "child": node}}

    def _typed(
        self, el: Element, node_id: str, attrs: dict[str, str], at: str, folder: str
    ) -> tuple[str | None, dict[str, Any]]:
        spec = self.registry.get(node_id)
        if node_id in FROM:
            allowed = PORTS.get(node_id, ())
            for key in [k for k in attrs if k not in allowed]:
                hint = did_you_mean(key, list(allowed)) if allowed else "it takes no ports"
                self.problem(el, f"{node_id} has no port {key!r}", at, hint)
            try:
                typ, params = FROM[node_id]({k: v for k, v in attrs.items() if k in allowed})
                for key in ("code", "when"):
                    if key in params:
                        check_script(
                            params[key], parse_script if typ == "script" else parse_condition
                        )
            except NotMapped as err:
                self.problem(el, f"{node_id}: {err.message}", at, err.hint)
                return None, {}
            spec = self.registry.get(typ)
        elif isinstance(spec, LeafSpec):
            typ, params = node_id, self._leaf_params(el, spec, attrs, at)
        elif isinstance(spec, Construct) and not spec.include:
            typ, params = node_id, self._params(el, spec.config, attrs, at)
        else:
            known = [*self.registry.names(), *FROM]
            self.problem(
                el,
                f"BT.CPP node {node_id!r} has no Crux counterpart",
                at,
                did_you_mean(node_id, known)
                if did_you_mean(node_id, known)
                else "register a leaf of that name (docs/trees.md, Writing a leaf) or replace it",
            )
            for kid in el.children:
                self.node(kid, "", at, folder)
            return None, {}
        assert spec is not None
        skip = set(self.refused) if node_id not in FROM else set()
        kids = [self.node(k, typ, at, folder) for k in el.children]
        fields = dict(params)
        if isinstance(spec, LeafSpec):
            if kids:
                self.problem(el, f"'{typ}' is a leaf: it takes no child nodes", at)
                return None, {}
            self._validate(el, spec.config, params, at, typ, skip)
            return typ, fields
        if not self._slots(el, spec, kids, fields, at):
            return None, {}
        config = self._validate(el, spec.config, params, at, typ, skip)
        if config is not None:
            for _key, message in config.child_problems(len(kids)):
                self.problem(el, message, at)
        return typ, fields

    def _slots(
        self, el: Element, spec: Construct, kids: list[Yaml | None], fields: dict[str, Any], at: str
    ) -> bool:
        """Put the children into the construct's slots; False after a problem."""
        ones = [s for s in spec.slots if isinstance(s, Child)]
        many = [s for s in spec.slots if isinstance(s, Children)]
        if many:
            problem = many[0].count_problem(spec.name, len(kids))
        else:
            n = len(ones)
            problem = (
                None
                if len(kids) == n
                else f"'{spec.name}' takes {n} child node(s), found {len(kids)}"
            )
        if problem is not None:
            self.problem(el, problem, at)
            return False
        if any(k is None for k in kids):
            return False
        if many:
            fields[many[0].key] = _unique([k for k in kids if k is not None])
        else:
            fields.update({s.key: k for s, k in zip(ones, kids, strict=True)})
        return True

    def _leaf_params(
        self, el: Element, spec: LeafSpec, attrs: dict[str, str], at: str
    ) -> dict[str, Any]:
        ports = {p.name for p in spec.cls.ports}
        params: dict[str, Any] = {}
        remaps: dict[str, str] = {}
        for key, text in attrs.items():
            if key in ports:
                entry = unbraced(text)
                if entry is None:
                    self.problem(
                        el,
                        f"port {key!r} of '{spec.name}' is {text!r}, not a {{key}}",
                        at,
                        "a port names the blackboard entry it reads or writes, in braces",
                    )
                else:
                    remaps[key] = "{" + entry + "}"
            else:
                params[key] = text
        out = self._params(el, spec.config, params, at)
        if remaps:
            out["ports"] = remaps
        return out

    def _params(
        self, el: Element, config: type[BaseModel], attrs: dict[str, str], at: str
    ) -> dict[str, Any]:
        params: dict[str, Any] = {}
        fields = list(config.model_fields)
        self.refused = set()
        for key, text in attrs.items():
            if key not in config.model_fields:
                self.problem(el, f"unknown port {key!r}", at, did_you_mean(key, fields))
                continue
            entry = unbraced(text)
            if entry is not None and key not in ("code", "when"):
                self.problem(
                    el,
                    f"{key}={text!r} reads the blackboard entry '{entry}': a Crux param is a "
                    "value fixed when the tree loads",
                    at,
                    "write the value (or a tree param, ${params.NAME}, in the YAML)",
                )
                self.refused.add(key)
                continue
            try:
                params[key] = decode(text, field_accepts(config, key))
            except NotMapped as err:
                self.problem(el, err.message, at)
                continue
            self._no_reference(el, key, text, at)
        return params

    def _no_reference(self, el: Element, key: str, text: str, at: str) -> None:
        if "${" in text:
            self.problem(
                el,
                f"{key}={text!r}: Crux reads ${{...}} in a value as a reference to the task or "
                "the tree's params",
                at,
                "write the value without '${'",
            )

    def _validate(
        self,
        el: Element,
        config: type[BaseModel],
        params: dict[str, Any],
        at: str,
        typ: str,
        skip: set[str],
    ) -> Any:
        """The validated config, or None after reporting its errors (but those of the
        params in `skip`, refused already)."""
        plain = {k: v for k, v in params.items() if k != "ports"}
        try:
            return config.model_validate(plain)
        except ValidationError as err:
            for e in err.errors():
                if e["loc"] and e["loc"][0] in skip:
                    continue  # reported already
                where = ".".join(str(p) for p in e["loc"])
                self.problem(el, f"'{typ}' param {where!r}: {e['msg']}", at)
            return None

    def _subtree(
        self, el: Element, tree_id: str, attrs: dict[str, str], at: str, folder: str
    ) -> tuple[str | None, dict[str, Any]]:
        if tree_id not in self.trees:
            self.problem(
                el,
                f"<SubTree ID={tree_id!r}> names no <BehaviorTree>",
                at,
                did_you_mean(tree_id, list(self.trees)),
            )
            return None, {}
        if tree_id in self.stack:
            self.problem(el, f"<SubTree ID={tree_id!r}> includes itself", at)
            return None, {}
        params: dict[str, Any] = {}
        for key, text in attrs.items():
            entry = unbraced(text)
            if entry is None:
                params[key] = decode(text)
                self._no_reference(el, key, text, at)
            elif entry != key:
                self.problem(
                    el,
                    f"{key}={text!r} remaps the subtree's entry '{key}' to '{entry}': Crux's "
                    "blackboard is one, not scoped per subtree",
                    at,
                    f"use '{entry}' inside the subtree (or the same name outside)",
                )
        path = self._place(tree_id, folder)
        if path is None:
            self.problem(el, f"<SubTree ID={tree_id!r}>: no file name for it", at)
            return None, {}
        if path not in self.written:
            self.written[path] = {"tree": _name(tree_id) or "subtree"}
            body = self._body(tree_id, str(PurePosixPath(path).parent))
            if body is not None:
                self.written[path]["root"] = body
        self.ports.setdefault(path, [])
        self.ports[path] += [k for k in params if k not in self.ports[path]]
        fields: dict[str, Any] = {"file": _relative(path, folder)}
        if params:
            fields["params"] = params
        return "subtree", fields

    def _place(self, tree_id: str, folder: str) -> str | None:
        """Where subtree `tree_id`, included from `folder`, is written (relative to the
        output's folder): its model's `file` (relative to `folder`) if that stays inside,
        else subtrees/ID.yaml."""
        key = (tree_id, folder)
        if key in self.where:
            return self.where[key]
        wanted = self.meta_files.get(tree_id, "")
        path = (
            _inside(PurePosixPath(folder) / wanted) if wanted.endswith((".yaml", ".yml")) else None
        )
        taken = {p for (i, _f), p in self.where.items() if i != tree_id}
        if path is None or path in taken:
            path = f"subtrees/{_name(tree_id) or 'subtree'}.yaml"
        if path in taken:
            return None
        self.where[key] = path
        return path


def _inside(path: PurePosixPath) -> str | None:
    """`path` without `.` and `..`, None when it leaves the output's folder or is absolute."""
    if path.is_absolute():
        return None
    parts: list[str] = []
    for part in path.parts:
        if part == "..":
            if not parts:
                return None
            parts.pop()
        elif part != ".":
            parts.append(part)
    return "/".join(parts) if parts else None


def _relative(path: str, folder: str) -> str:
    """`path` (from the output's folder) as an include written in a file in `folder`."""
    up = [p for p in PurePosixPath(folder).parts if p != "."]
    target = PurePosixPath(path).parts
    common = 0
    while common < min(len(up), len(target) - 1) and up[common] == target[common]:
        common += 1
    return "/".join([".."] * (len(up) - common) + list(target[common:]))


def _name(text: str) -> str:
    """A BT.CPP name as a Crux node name (letters, digits, `_`, `.`, `-`)."""
    name = NAME_CHARS.sub("_", text.strip())[:100]
    return name if name[:1] not in ("", ".", "-") else f"_{name}"[:100] if name else ""


def _unique(kids: list[Yaml]) -> list[Yaml]:
    """Siblings with distinct names (BT.CPP allows two of one name, Crux's paths do not):
    the second `task` becomes `task_2`."""
    seen: set[str] = set()
    for kid in kids:
        if isinstance(kid, dict):
            fields = next(iter(kid.values()))
            name = fields.get("name") if isinstance(fields, dict) else None
            if name is not None:
                new, n = name, 1
                while new in seen:
                    n += 1
                    new = f"{name}_{n}"
                fields["name"] = new
                seen.add(new)
    return kids


def _params_first(doc: dict[str, Any]) -> dict[str, Any]:
    order = ["tree", "params", "root"]
    return {k: doc[k] for k in order if k in doc}


def import_file(file: Path, registry: Registry, out_name: str, main: str | None = None) -> Imported:
    """The tree files (relative path -> YAML) for the BT.CPP XML in `file` (its tree `main`,
    by default the one the file names), or its problems."""
    shown = str(file)
    try:
        data = file.read_bytes()
        root = parse(data)
    except OSError as err:
        return Imported({}, [Problem(shown, 1, 1, f"cannot read it: {err.strerror}")])
    except XmlError as err:
        return Imported({}, [Problem(shown, err.line, err.col, err.message)])
    return Importer(registry, file, shown).run(root, out_name, main)
