"""Compile YAML tree files into py_trees trees; every problem is collected before failing.

Grammar (documented for authors in docs/trees.md):

    tree: NAME                 # optional, defaults to the file stem
    description: TEXT          # optional
    params: {P: {default: V, description: TEXT}, ...}   # no default = required
    root: NODE

    NODE := {TYPE: {name: N, PARAM: VALUE, ..., children: [NODE...] | child: NODE}}
          | {COMPOSITE: [NODE...]}            # shorthand for children
          | TYPE                              # a leaf without params

Every node gets a path (`main/retry/grasp`), from its `name` or its type (numbered when
siblings share a type); sibling paths must be unique. `compile_tree` raises `TreeInvalid`
with all problems, or returns a `CompiledTree` whose nodes map back to file and line.

Includes stay inside the project: the folder of the tree file given to `compile_tree`, with
its subfolders, and for a variant's substitutions also the variant file's folder. A subtree
`file` that is absolute or resolves (`..`, symlinks) outside it is refused at the include's
own line, so no file elsewhere is read or quoted; so is one whose name does not end in
`.yaml` / `.yml` (a tree file), so no other file of the project is read and quoted either.

Params typed with a `behaviours.leaf.TaskName` marker (objects, cameras) are checked against
the task spec when one is given. A param value that is exactly `${params.X}` is reported
where X's value was written (the includer's `params:` entry or X's default), since that is
the text to fix; the message names the node and line that use it.
"""

from __future__ import annotations

import os
import re
import uuid
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, TypeVar, get_args

import yaml
from py_trees.behaviour import Behaviour
from pydantic import BaseModel, ValidationError

from behaviours.constructs import SubtreeConfig
from behaviours.context import RunContext
from behaviours.leaf import Leaf, TaskName
from behaviours.registry import Children, Construct, Registry, load_registry
from crux.problems import Problem, Problems, TreeInvalid, did_you_mean, echo
from crux.references import UNRESOLVED, Scope, resolve
from crux.variants import Rule, Variant, root_rules, unmatched, whole_tree
from crux.yaml_source import STR, compose_file, items, kind, long_name, to_python, walk
from skills.task_spec import TaskSpec

HEADER_KEYS = ("tree", "description", "params", "root")
TREE_SUFFIXES = (".yaml", ".yml")  # an include names a tree file, never any other file
# Node names become path segments (`main/retry/grasp`) and Graphviz ids: keep them plain.
NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*\Z")
NAME_USE = {"name": "it is part of node paths", "tree": "it names the tree in traces and pages"}
PARAM_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")  # ASCII only: no look-alike letters
PARAM_KEYS = ("default", "description")
PARAM_REF = re.compile(r"^\$\{\s*params\.([A-Za-z_][A-Za-z0-9_]*)\s*\}$")
Origin = tuple[str, yaml.Mark]  # where a tree param's value was written: file, mark
MISSPELT = {"children": "child", "child": "children"}  # a slot's key -> its usual mistake


@dataclass(frozen=True)
class NodeInfo:
    """Where a compiled node came from."""

    path: str
    type: str
    file: str
    line: int
    col: int
    params: dict[str, Any]  # validated params that differ from their defaults
    replaced: str = ""  # type of the node a variant's substitution rule replaced here


@dataclass
class CompiledTree:
    """A validated tree ready to tick, with the source of each node."""

    name: str
    root: Behaviour
    context: RunContext
    nodes: dict[uuid.UUID, NodeInfo]
    files: list[str]
    variant: str = ""  # name of the variant compiled in, if any

    def info(self, node: Behaviour) -> NodeInfo:
        return self.nodes[node.id]

    def find(self, path: str) -> Behaviour:
        """The node at `path`; KeyError (with the closest path) if there is none."""
        for node in self.root.iterate():
            if self.nodes[node.id].path == path:
                return node
        paths = [i.path for i in self.nodes.values()]
        raise KeyError(f"no node at '{path}' ({did_you_mean(path, paths)})")

    def leaves(self) -> list[Leaf]:
        return [n for n in self.root.iterate() if isinstance(n, Leaf)]


def compile_tree(
    file: str | Path,
    *,
    registry: Registry | None = None,
    task: Mapping[str, Any] | None = None,
    task_file: str = "",
    params: Mapping[str, Any] | None = None,
    context: RunContext | None = None,
    variant: Variant | None = None,
) -> CompiledTree:
    """Load, validate and build `file`; raises TreeInvalid listing every problem.

    `task` is what `${task...}` resolves against and becomes `context.task` (leaves see the
    same spec); `context` carries the robot, if any. `variant`'s substitution rules replace
    the nodes they match (its task overlay is already in `task`: `crux.task.load_task`).
    """
    context = context if context is not None else RunContext()
    if task is not None:
        context.task = task
    compiler = _Compiler(registry or load_registry(), context, task, task_file, variant)
    compiler.roots = [Path(file).resolve().parent]
    if variant is not None:
        compiler.roots.append(Path(variant.file).resolve().parent)
    shown = str(file)
    name, root = compiler.tree_file(
        Path(file).resolve(), shown, dict(params or {}), {}, None, "", {}
    )
    if variant is not None:
        unmatched(variant, compiler.paths, compiler.used, compiler.problems)
        whole_tree(variant, compiler.paths, compiler.refused, compiler.problems)
    compiler.problems.raise_if_any()
    assert root is not None and name is not None  # no problems means a root was built
    label = variant.name if variant is not None else ""
    return CompiledTree(name, root, context, compiler.nodes, compiler.files, label)


def validate_tree(file: str | Path, **kwargs: Any) -> list[Problem]:
    """Every problem in `file` (empty when valid); same arguments as `compile_tree`."""
    try:
        compile_tree(file, **kwargs)
    except TreeInvalid as err:
        return err.problems
    return []


Entry = tuple[yaml.Node | None, yaml.Node]  # (key node, value node) of one field
M = TypeVar("M", bound=BaseModel)


class _Compiler:
    def __init__(
        self,
        registry: Registry,
        context: RunContext,
        task: Mapping[str, Any] | None,
        task_file: str,
        variant: Variant | None = None,
    ):
        self.registry = registry
        self.variant = variant
        self.used: set[str] = set()  # patterns of the rules that replaced a node
        self.paths: list[str] = []  # every node path met, built or not (for hints)
        self.substituting = False  # inside a replacement: rules do not apply again
        self.refused: frozenset[str] = frozenset()  # patterns matching the root: not applied
        self.context = context
        self.task = task
        self.task_file = task_file
        self.problems = Problems()
        self.nodes: dict[uuid.UUID, NodeInfo] = {}
        self.files: list[str] = []
        self.stack: list[tuple[Path, str]] = []  # files being compiled (resolved, shown)
        self.roots: list[Path] = []  # the project: folders an include may resolve into
        self.origins: list[dict[str, Origin]] = []  # per file on the stack: its params' origins
        self.named: set[tuple[str, int, int, str]] = set()  # value problems reported (once)
        self.types = registry.names()
        self.slot_keys = {s.key for c in registry.constructs() for s in c.slots}
        self.includes = {c.name for c in registry.constructs() if c.include}

    # -- files -----------------------------------------------------------------------------
    def tree_file(
        self,
        real: Path,
        shown: str,
        given: dict[str, Any],
        given_marks: dict[str, yaml.Mark],
        ref: tuple[str, yaml.Mark, str] | None,
        parent: str,
        origins: dict[str, Origin],
    ) -> tuple[str | None, Behaviour | None]:
        """Compile one tree file with parameter values `given` by the includer (or the user);
        `origins` says where the includer wrote each of them."""
        node = compose_file(real, shown, self.problems)
        if node is None:
            return None, None
        self.files.append(shown)
        header = self.header(node, shown)
        if header is None:
            return None, None
        name, spec, root = header
        params: dict[str, Any] = {}
        here: dict[str, Origin] = {}
        task_scope = Scope(self.task, {}, self.task_file)
        for pname, (knode, default) in spec.items():
            if pname in given:
                params[pname] = given[pname]
                if pname in origins:
                    here[pname] = origins[pname]
            elif default is not None:
                params[pname] = self.value(default, shown, task_scope, "")[0]
                here[pname] = (shown, default.start_mark)
            elif ref is not None:
                rfile, rmark, rpath = ref
                self.problems.at(rfile, rmark, f"subtree {shown} needs param {echo(pname)}", rpath)
            else:
                self.problems.at(
                    shown,
                    knode.start_mark,
                    f"param '{pname}' has no default and no value was given",
                    hint="give it a default",
                )
        for pname in given:
            if pname not in spec:
                where = ref[0] if ref else shown
                self.problems.at(
                    where,
                    given_marks.get(pname),
                    f"{shown} declares no param {echo(pname)}",
                    ref[2] if ref else "",
                    did_you_mean(pname, spec),
                )
        if root is None:
            return name, None
        self.stack.append((real, shown))
        self.origins.append(here)
        names = self.child_names([root], shown, parent)
        behaviour = self.node(
            root, shown, Scope(self.task, params, self.task_file), parent, names[0]
        )
        self.origins.pop()
        self.stack.pop()
        return name or real.stem, behaviour

    def header(
        self, node: yaml.Node, file: str
    ) -> tuple[str | None, dict[str, tuple[yaml.Node, yaml.Node | None]], yaml.Node | None] | None:
        if not isinstance(node, yaml.MappingNode):
            self.problems.at(
                file, node.start_mark, f"a tree file is a mapping with `root:`, found {kind(node)}"
            )
            return None
        fields = {key: (knode, vnode) for key, knode, vnode in items(node)}
        for key, (knode, _v) in fields.items():
            if key in HEADER_KEYS:
                continue
            if key in self.types:
                self.problems.at(
                    file,
                    knode.start_mark,
                    f"node '{key}' at the top level",
                    hint="put it under root:",
                )
            else:
                hint = did_you_mean(key, HEADER_KEYS)
                self.problems.at(
                    file, knode.start_mark, f"unknown top-level key {echo(key)}", hint=hint
                )
        name: str | None = None
        for key in ("tree", "description"):
            if key in fields:
                vnode = fields[key][1]
                if not (isinstance(vnode, yaml.ScalarNode) and vnode.tag == STR and vnode.value):
                    self.problems.at(file, vnode.start_mark, f"`{key}` must be a non-empty string")
                elif key == "tree":
                    name = vnode.value
                    self.check_name(vnode, file, "", what="tree")
        spec: dict[str, tuple[yaml.Node, yaml.Node | None]] = {}
        if "params" in fields:
            spec = self.param_spec(fields["params"][1], file)
        if "root" not in fields:
            self.problems.at(file, node.start_mark, "tree file has no `root:` node")
            return name, spec, None
        return name, spec, fields["root"][1]

    def param_spec(
        self, node: yaml.Node, file: str
    ) -> dict[str, tuple[yaml.Node, yaml.Node | None]]:
        spec: dict[str, tuple[yaml.Node, yaml.Node | None]] = {}
        if _is_null(node):
            return spec
        if not isinstance(node, yaml.MappingNode):
            self.problems.at(
                file, node.start_mark, f"`params` must be a mapping, found {kind(node)}"
            )
            return spec
        for pname, knode, vnode in items(node):
            if not PARAM_NAME.match(pname):  # too long a key: reported by yaml_source
                self.problems.at(
                    file,
                    knode.start_mark,
                    f"param name {echo(pname)} is not an identifier",
                    hint="ASCII letters, digits and '_', not starting with a digit",
                )
                continue
            default: yaml.Node | None = None
            if isinstance(vnode, yaml.MappingNode):
                for key, k2, v2 in items(vnode):
                    if key == "default":
                        default = v2
                    elif key != "description":
                        hint = did_you_mean(key, PARAM_KEYS)
                        self.problems.at(
                            file,
                            k2.start_mark,
                            f"unknown key {echo(key)} in param '{pname}'",
                            hint=hint,
                        )
            elif not _is_null(vnode):
                self.problems.at(
                    file,
                    vnode.start_mark,
                    f"param '{pname}' is declared with {kind(vnode)}",
                    hint=f"write {pname}: {{default: ...}} (or null when required)",
                )
            spec[pname] = (knode, default)
        return spec

    # -- nodes -----------------------------------------------------------------------------
    def child_names(self, kids: list[yaml.Node], file: str, parent: str) -> list[str]:
        """Names of sibling nodes: explicit `name`, else the type (numbered when repeated)."""
        peeks = [_peek(k, self.includes) for k in kids]
        defaults = Counter(base for explicit, _m, base in peeks if explicit is None)
        counters: Counter[str] = Counter()
        names = []
        for explicit, _mark, base in peeks:
            if explicit is not None:
                names.append(explicit)
            elif defaults[base] > 1:
                counters[base] += 1
                names.append(f"{base}_{counters[base]}")
            else:
                names.append(base)
        first: dict[str, yaml.Mark] = {}
        for n, (_e, mark, _b) in zip(names, peeks, strict=True):
            if n in first:
                self.problems.at(
                    file,
                    mark,
                    f"duplicate node name {echo(n)} (first on line {first[n].line + 1})",
                    f"{parent}/{n}" if parent else n,
                    "sibling paths must be unique: give each a distinct `name`",
                )
            else:
                first[n] = mark
        return names

    def node(
        self, node: yaml.Node, file: str, scope: Scope, parent: str, name: str
    ) -> Behaviour | None:
        path = f"{parent}/{name}" if parent else name
        self.paths.append(path)
        if not parent and self.variant is not None:  # the tree's root is never substituted
            self.refused = root_rules(self.variant, path, self.problems)
            self.used |= self.refused
        rule = self.rule_at(path) if parent else None
        if rule is not None:
            return self.substitute(rule, node, scope, parent, name)
        if isinstance(node, yaml.ScalarNode) and node.tag == STR and node.value:
            typ, key_node, value = node.value, node, None
        elif isinstance(node, yaml.MappingNode) and len(node.value) == 1:
            key_node, value = node.value[0]
            typ = key_node.value
        else:
            found = (
                ", ".join(k.value for k, _v in node.value)
                if isinstance(node, yaml.MappingNode)
                else ""
            )
            hint = "indent the params under the type key" if found else ""
            empty = isinstance(node, yaml.MappingNode) and not node.value
            what = f"keys {found}" if found else "an empty mapping" if empty else kind(node)
            self.problems.at(
                file,
                node.start_mark,
                f"a node is a mapping with one key, its type; found {what}",
                path,
                hint,
            )
            return None
        construct = self.registry.construct(typ)
        spec = self.registry.leaf(typ)
        if construct is None and spec is None:
            self.problems.at(
                file,
                key_node.start_mark,
                f"unknown node type {echo(typ)}",
                path,
                did_you_mean(typ, self.types),
            )
            self.salvage(value, file, scope, path)
            return None
        list_slot = construct.list_slot if construct is not None else None
        list_key = list_slot.key if list_slot is not None else None
        fields = self.fields(value, file, typ, list_key, path)
        if fields is None:
            return None
        if "name" in fields:
            self.check_name(fields.pop("name")[1], file, path)
        if construct is not None:
            return self.construct(construct, name, path, fields, file, scope, key_node)
        assert spec is not None
        config = self.config(spec.config, fields, file, scope, path, key_node, typ, ())
        if config is None:
            return None
        try:
            behaviour = spec.cls(name, config, self.context)
        except Exception as err:  # a leaf's own checks in __init__: report, don't crash
            self.problems.at(file, key_node.start_mark, f"'{typ}' cannot be built: {err}", path)
            return None
        behaviour.path = path
        self.record(behaviour, path, typ, file, key_node, config)
        return behaviour

    def rule_at(self, path: str) -> Rule | None:
        """The variant's rule for the node at `path` (none inside a replacement)."""
        if self.variant is None or self.substituting:
            return None
        return self.variant.rule_for(path, self.refused)

    def leaf_slot(self, typ: str, key: str, node: yaml.Node, file: str, at: str, path: str) -> bool:
        """A leaf-only slot's node (a guard's condition, at path `at`) is a leaf, as written and
        as a variant's substitution would replace it: a construct is a problem there."""
        rule = self.rule_at(at)
        if rule is not None and self.variant is not None:
            node, file = rule.node, self.variant.file
        found = _type_of(node)
        if self.registry.construct(found) is None:
            return True
        if rule is not None:
            self.used.add(rule.pattern)  # it matched; the problem is what it puts there
        by = f" (put there by the substitution '{rule.pattern}')" if rule is not None else ""
        self.problems.at(
            file,
            node.start_mark,
            f"a {typ}'s {key} must be a leaf, found '{found}'{by}",
            path,
            "use a condition leaf such as check",
        )
        return False

    def substitute(
        self, rule: Rule, original: yaml.Node, scope: Scope, parent: str, name: str
    ) -> Behaviour | None:
        """Compile the variant's node in place of `original`, under the same path and scope."""
        assert self.variant is not None
        self.used.add(rule.pattern)
        shown = self.variant.file
        self.substituting = True
        self.stack.append((Path(shown).resolve(), shown))  # its subtree files are relative to it
        behaviour = self.node(rule.node, shown, scope, parent, name)
        self.stack.pop()
        self.substituting = False
        if behaviour is not None:
            was = "node"
            if isinstance(original, yaml.ScalarNode):
                was = original.value
            elif isinstance(original, yaml.MappingNode) and len(original.value) == 1:
                was = original.value[0][0].value
            self.nodes[behaviour.id] = replace(self.nodes[behaviour.id], replaced=was)
        return behaviour

    def fields(
        self, value: yaml.Node | None, file: str, typ: str, list_key: str | None, path: str
    ) -> dict[str, Entry] | None:
        """The node's keys; a list is the `list_key` slot's nodes (`{sequence: [...]}`)."""
        if value is None or _is_null(value):
            return {}
        if isinstance(value, yaml.SequenceNode) and list_key is not None:
            return {list_key: (None, value)}
        if isinstance(value, yaml.MappingNode):
            return {key: (knode, vnode) for key, knode, vnode in items(value)}
        self.problems.at(
            file, value.start_mark, f"'{typ}' takes a mapping of params, found {kind(value)}", path
        )
        return None

    def check_name(self, node: yaml.Node, file: str, path: str, what: str = "name") -> None:
        """A node's `name` (or the file's `tree:` name): short, and safe in paths and pages."""
        too_long = long_name(node.value) if isinstance(node, yaml.ScalarNode) else None
        if too_long is not None:
            self.problems.at(file, node.start_mark, f"`{what}` {too_long}", path)
        elif not _valid_name(node):
            self.problems.at(
                file,
                node.start_mark,
                f"`{what}` must be letters, digits, '_', '-' or '.' ({NAME_USE[what]}); "
                f"found {kind(node)}",
                path,
            )

    def salvage(self, value: yaml.Node | None, file: str, scope: Scope, path: str) -> None:
        """Check the children of an unknown node too, so one typo does not hide the rest."""
        kids: list[yaml.Node] = []
        if isinstance(value, yaml.SequenceNode):
            kids = list(value.value)
        elif isinstance(value, yaml.MappingNode):
            for key, _k, v in items(value):
                if key in self.slot_keys:
                    kids += v.value if isinstance(v, yaml.SequenceNode) else [v]
        for kid, n in zip(kids, self.child_names(kids, file, path), strict=True):
            self.node(kid, file, scope, path, n)

    def construct(
        self,
        c: Construct,
        name: str,
        path: str,
        fields: dict[str, Entry],
        file: str,
        scope: Scope,
        key_node: yaml.Node,
    ) -> Behaviour | None:
        """Build construct `c`: its params, then the nodes of its slots in order."""
        typ = c.name
        if c.include:
            return self.subtree(c, name, path, fields, file, scope, key_node)
        structural = tuple(slot.key for slot in c.slots)
        params = {k: v for k, v in fields.items() if k not in structural}
        for slot in c.slots:
            wrong = MISSPELT.get(slot.key)
            if wrong is not None and wrong in params:
                knode = params.pop(wrong)[0]
                what = "a list of nodes" if isinstance(slot, Children) else "exactly one node"
                self.problems.at(
                    file,
                    knode.start_mark if knode else None,
                    f"'{typ}' takes `{slot.key}` ({what}), not `{wrong}`",
                    path,
                    f"rename `{wrong}` to `{slot.key}`",
                )
        config = self.config(c.config, params, file, scope, path, key_node, typ, structural)
        kid_nodes: list[yaml.Node] = []
        leaf_only: list[str] = []  # per child: its slot's key when only a leaf fits there
        ok = True
        for slot in c.slots:
            entry = fields.get(slot.key)
            if isinstance(slot, Children):
                if entry is None:
                    self.problems.at(file, key_node.start_mark, f"'{typ}' needs `{slot.key}`", path)
                    ok = False
                elif not isinstance(entry[1], yaml.SequenceNode):
                    msg = f"`{slot.key}` must be a list of nodes, found {kind(entry[1])}"
                    self.problems.at(file, entry[1].start_mark, msg, path)
                    ok = False
                elif (count := slot.count_problem(typ, len(entry[1].value))) is not None:
                    self.problems.at(file, entry[1].start_mark, count, path)
                    ok = False
                else:
                    kid_nodes += entry[1].value
                    leaf_only += [""] * len(entry[1].value)
            elif entry is None:
                self.problems.at(file, key_node.start_mark, f"'{typ}' needs a `{slot.key}`", path)
                ok = False
            elif isinstance(entry[1], yaml.SequenceNode):
                n = len(entry[1].value)
                self.problems.at(
                    file,
                    entry[1].start_mark,
                    f"`{slot.key}` is one node, found a list of {n}",
                    path,
                    "wrap the nodes in a sequence",
                )
                ok = False
            else:
                kid_nodes.append(entry[1])
                leaf_only.append(slot.key if slot.leaf else "")
        names = self.child_names(kid_nodes, file, path)
        if ok:  # a child that is not a leaf where one must be is not compiled: its own
            keep = [  # problems would only bury this one
                i
                for i, key in enumerate(leaf_only)
                if not key
                or self.leaf_slot(typ, key, kid_nodes[i], file, f"{path}/{names[i]}", path)
            ]
            ok = len(keep) == len(kid_nodes)
            kid_nodes, names = [kid_nodes[i] for i in keep], [names[i] for i in keep]
        kids = [self.node(k, file, scope, path, n) for k, n in zip(kid_nodes, names, strict=True)]
        if config is not None and kid_nodes:
            for key, message in config.child_problems(len(kid_nodes)):
                self.problems.at(file, _field_mark(fields, key, key_node), message, path)
                ok = False
        built = [k for k in kids if k is not None]
        if not ok or config is None or len(built) < len(kids):
            return None
        behaviour = c.build(name, config, built, self.context)
        self.record(behaviour, path, typ, file, key_node, config)
        return behaviour

    def subtree(
        self,
        c: Construct,
        name: str,
        path: str,
        fields: dict[str, Entry],
        file: str,
        scope: Scope,
        key_node: yaml.Node,
    ) -> Behaviour | None:
        allowed = list(SubtreeConfig.model_fields)
        for key, (knode, _v) in fields.items():
            if key not in allowed:
                hint = did_you_mean(key, allowed)
                self.problems.at(
                    file, _mark_of(knode), f"unknown key {echo(key)} for 'subtree'", path, hint
                )
        entry = fields.get("file")
        if entry is None:
            self.problems.at(file, key_node.start_mark, "'subtree' needs a `file`", path)
            return None
        fnode = entry[1]
        if not (isinstance(fnode, yaml.ScalarNode) and fnode.tag == STR and fnode.value):
            self.problems.at(file, fnode.start_mark, "`file` must be a path (a string)", path)
            return None
        here = self.stack[-1][0]  # the file being compiled
        written = here.parent / fnode.value
        real = written if "\0" in fnode.value else written.resolve()  # NUL: no such path
        outside = "" if real is written else self.outside(fnode.value, real)
        if outside:
            self.problems.at(file, fnode.start_mark, outside, path, "keep subtrees in the project")
            return None
        if real is written or {written.suffix, real.suffix} - set(TREE_SUFFIXES):
            self.problems.at(
                file,
                fnode.start_mark,
                f"subtree file {echo(fnode.value)} is not a tree file (a tree file's name "
                f"ends in {' or '.join(TREE_SUFFIXES)})",
                path,
                "a subtree is another tree's YAML file; no other file is read",
            )
            return None
        shown = os.path.normpath(os.path.join(os.path.dirname(file), fnode.value))
        chain = [s for r, s in self.stack]
        if real in [r for r, _s in self.stack]:
            start = [r for r, _s in self.stack].index(real)
            cycle = " -> ".join([*chain[start:], shown])
            self.problems.at(file, fnode.start_mark, f"include cycle: {cycle}", path)
            return None
        if not real.is_file():
            near = [p.stem for p in real.parent.glob("*.yaml")] if real.parent.is_dir() else []
            self.problems.at(
                file,
                fnode.start_mark,
                f"no such tree file {echo(fnode.value)} (looked for {shown})",
                path,
                did_you_mean(real.stem, near),
            )
            return None
        given: dict[str, Any] = {}
        marks: dict[str, yaml.Mark] = {}
        origins: dict[str, Origin] = {}
        pentry = fields.get("params")
        if pentry is not None and not _is_null(pentry[1]):
            pnode = pentry[1]
            if not isinstance(pnode, yaml.MappingNode):
                self.problems.at(
                    file, pnode.start_mark, f"`params` must be a mapping, found {kind(pnode)}", path
                )
                return None
            for key, knode, vnode in items(pnode):
                given[key] = self.value(vnode, file, scope, path)[0]
                marks[key] = knode.start_mark
                origins[key] = self.origin(vnode, file)[:2]
        config = self.subtree_config(fnode.value, given, fields, file, path, key_node)
        _name, child = self.tree_file(
            real, shown, given, marks, (file, key_node.start_mark, path), path, origins
        )
        if child is None or config is None:
            return None
        behaviour = c.build(name, config, [child], self.context)
        self.record(behaviour, path, c.name, file, key_node, config)
        return behaviour

    def outside(self, text: str, real: Path) -> str:
        """Why the include `text` (resolved to `real`) leaves the project; '' when it stays."""
        if Path(text).is_absolute():
            return f"subtree file {echo(text)} is an absolute path: write it relative to this file"
        if any(real.is_relative_to(root) for root in self.roots):
            return ""
        return (
            f"subtree file {echo(text)} is outside the project {echo(str(self.roots[0]))}: "
            "includes stay in the folder of the tree given to crux (or of the variant)"
        )

    def subtree_config(
        self,
        text: str,
        given: dict[str, Any],
        fields: dict[str, Entry],
        file: str,
        path: str,
        key_node: yaml.Node,
    ) -> SubtreeConfig | None:
        """The include's validated config (NaN or inf passed as a param is reported here);
        params whose references failed are left out: they are reported already."""
        params = {k: v for k, v in given.items() if v is not UNRESOLVED}
        try:
            return SubtreeConfig(file=text, params=params)
        except ValidationError as err:
            self.report(err, fields, set(), file, path, key_node, "subtree", SubtreeConfig)
            return None

    # -- values ----------------------------------------------------------------------------
    def value(self, node: yaml.Node, file: str, scope: Scope, path: str) -> tuple[Any, bool]:
        """(python value, ok) of a node with references resolved in `scope`."""
        ok = True

        def on_string(s: yaml.ScalarNode) -> Any:
            nonlocal ok
            v = resolve(s, scope, file, self.problems, path)
            if v is UNRESOLVED:
                ok = False
            return v

        result = to_python(node, on_string)
        return (result if ok else UNRESOLVED), ok

    def config(
        self,
        model: type[M],
        fields: dict[str, Entry],
        file: str,
        scope: Scope,
        path: str,
        owner: yaml.Node,
        typ: str,
        structural: tuple[str, ...],
    ) -> M | None:
        """Validate a node's params with its pydantic model; each error at its own line."""
        data: dict[str, Any] = {}
        failed: set[str] = set()
        known = list(model.model_fields)
        for key, (knode, vnode) in fields.items():
            if key not in model.model_fields:
                moved = getattr(model, "renamed_params", {}).get(key)
                text = f"unknown param {echo(key)} for '{typ}'"
                if moved is not None:
                    self.problems.at(file, _mark_of(knode), f"{text}: it is now {moved}", path)
                else:
                    hint = did_you_mean(key, [*known, *structural, "name"])
                    self.problems.at(file, _mark_of(knode), text, path, hint)
                failed.add(key)
                continue
            value, ok = self.value(vnode, file, scope, path)
            if ok:
                data[key] = value
            else:
                failed.add(key)
        misnamed = self.check_names(model, fields, data, file, path, typ)
        try:
            config = model.model_validate(data)
        except ValidationError as err:
            self.report(err, fields, failed, file, path, owner, typ, model, misnamed)
            return None
        return None if failed else config

    def report(
        self,
        err: ValidationError,
        fields: dict[str, Entry],
        failed: set[str],
        file: str,
        path: str,
        owner: yaml.Node,
        typ: str,
        model: type[BaseModel],
        misnamed: bool = False,
    ) -> None:
        """Pydantic errors at their own lines; with `misnamed` (a param names nothing in the
        task), the node's cross-field errors are left out: they compare that wrong name."""
        merged: dict[tuple[str, int, int], tuple[str, yaml.Mark, list[str]]] = {}
        for e in err.errors(include_url=False):
            loc = e["loc"]
            if (loc and loc[0] in failed) or (misnamed and not loc):
                continue
            if e["type"] == "missing" and len(loc) == 1:
                field = model.model_fields[str(loc[0])]
                hint = field.description or ""
                self.problems.at(
                    file, owner.start_mark, f"'{typ}' needs param '{loc[0]}'", path, hint
                )
                continue
            mark, where = _locate(fields, loc, owner, e["type"] == "extra_forbidden")
            quiet = not loc or e["type"] in ("missing", "extra_forbidden")
            text = e["msg"] if quiet else f"{e['msg']}, got {echo(e['input'])}"
            subject = f"param '{where}'" if where else f"'{typ}'"
            at, note = file, ""
            entry = fields.get(str(loc[0])) if loc else None
            if entry is not None and e["type"] != "extra_forbidden":
                at, mark, note = self.origin(entry[1], file)
            if note:
                subject = f"'{typ}' {subject} (given {note})"
            key = (at, mark.line, mark.column)
            merged.setdefault(key, (at, mark, [subject]))[2].append(text)
        for at, mark, (subject, *texts) in merged.values():
            reason = "; or ".join(dict.fromkeys(texts))
            seen = (at, mark.line, mark.column, reason)
            if seen in self.named:  # one value passed to several leaves: one problem
                continue
            self.named.add(seen)
            self.problems.at(at, mark, f"{subject}: {reason}", path)

    def origin(self, node: yaml.Node, file: str) -> tuple[str, yaml.Mark, str]:
        """(file, mark, note) of where a param value was written: for a value that is exactly
        `${params.X}`, where X got its value (note: how it is used here), else `node` itself."""
        name = _param_ref(node)
        if name is not None and self.origins and name in self.origins[-1]:
            at, mark = self.origins[-1][name]
            used = node.start_mark
            return at, mark, f"as ${{params.{name}}} at {file}:{used.line + 1}:{used.column + 1}"
        return file, node.start_mark, ""

    def check_names(
        self,
        model: type[BaseModel],
        fields: dict[str, Entry],
        data: dict[str, Any],
        file: str,
        path: str,
        typ: str,
    ) -> bool:
        """Params marked `TaskName` must name an entry of the task spec (when one is given);
        True when one does not."""
        misnamed = False
        if self.task is None:
            return misnamed
        for key, field in model.model_fields.items():
            marker = _task_name(field.metadata, field.annotation)
            value = data.get(key)
            if marker is None or not isinstance(value, str) or key not in fields:
                continue
            names = _defined(self.task, marker.section)
            if names is None or value in names:
                continue
            misnamed = True
            at, mark, note = self.origin(fields[key][1], file)
            seen = (at, mark.line, mark.column, value)
            if seen in self.named:  # one name passed to several leaves: one problem
                continue
            self.named.add(seen)
            where = f"task spec {self.task_file}".rstrip()
            subject = f"'{typ}' param '{key}'" + (f" (given {note})" if note else "")
            self.problems.at(
                at,
                mark,
                f"{subject}: no {marker.what} {echo(value)} in {where}",
                path,
                did_you_mean(value, names),
            )
        return misnamed

    def record(
        self,
        behaviour: Behaviour,
        path: str,
        typ: str,
        file: str,
        key: yaml.Node,
        config: BaseModel,
    ) -> None:
        mark = key.start_mark
        params = config.model_dump(exclude_defaults=True)
        self.nodes[behaviour.id] = NodeInfo(path, typ, file, mark.line + 1, mark.column + 1, params)


def _param_ref(node: yaml.Node) -> str | None:
    """X when `node` is a string scalar that is exactly `${params.X}`."""
    if isinstance(node, yaml.ScalarNode) and node.tag == STR:
        match = PARAM_REF.match(node.value)
        if match:
            return match.group(1)
    return None


def _task_name(metadata: list[Any], annotation: Any) -> TaskName | None:
    """The TaskName marker of a field: in its metadata, or inside an optional's Annotated."""
    for item in metadata:
        if isinstance(item, TaskName):
            return item
    for arg in get_args(annotation):
        found = _task_name(list(getattr(arg, "__metadata__", ())), arg)
        if found is not None:
            return found
    return None


def _defined(task: Mapping[str, Any], section: str) -> list[str] | None:
    """The names at `section` of the task mapping (keys of a mapping, items of a list), or
    the task spec model's default there when the file leaves it out; None when unknown."""
    value: Any = task
    for part in section.split("."):
        if not (isinstance(value, Mapping) and part in value):
            value = _spec_default(section)
            break
        value = value[part]
    if isinstance(value, Mapping):
        return [str(k) for k in value]
    if isinstance(value, list | tuple):
        return [str(v) for v in value]
    return None


def _spec_default(section: str) -> Any:
    """The default `TaskSpec` gives the field at dotted `section` (None if it has none)."""
    model: Any = TaskSpec
    field = None
    for part in section.split("."):
        fields = getattr(model, "model_fields", {})
        if part not in fields:
            return None
        field = fields[part]
        model = field.annotation
    if field is None or field.is_required():
        return None
    return field.get_default(call_default_factory=True)


def _valid_name(node: yaml.Node) -> bool:
    return isinstance(node, yaml.ScalarNode) and node.tag == STR and bool(NAME.match(node.value))


def _is_null(node: yaml.Node) -> bool:
    return isinstance(node, yaml.ScalarNode) and node.tag.endswith(":null")


def _mark_of(node: yaml.Node | None) -> yaml.Mark | None:
    return node.start_mark if node is not None else None


def _field_mark(fields: dict[str, Entry], key: str, owner: yaml.Node) -> yaml.Mark:
    entry = fields.get(key)
    return entry[1].start_mark if entry is not None else owner.start_mark


def _type_of(node: yaml.Node) -> str | None:
    """The type a node is written as (its only key, or the scalar), without validating it."""
    if isinstance(node, yaml.ScalarNode):
        return node.value if node.tag == STR else None
    if isinstance(node, yaml.MappingNode) and len(node.value) == 1:
        return node.value[0][0].value
    return None


def _peek(node: yaml.Node, includes: set[str]) -> tuple[str | None, yaml.Mark, str]:
    """(explicit name, mark, default name) of a node, without validating it; an include
    (a type in `includes`) is named after its file."""
    if isinstance(node, yaml.ScalarNode):
        plain = node.tag == STR and NAME.match(node.value)
        return None, node.start_mark, node.value if plain else "node"
    if not (isinstance(node, yaml.MappingNode) and len(node.value) == 1):
        return None, node.start_mark, "node"
    key, value = node.value[0]
    base = key.value
    if isinstance(value, yaml.MappingNode):
        for k, v in value.value:
            if k.value == "name" and _valid_name(v):
                return v.value, v.start_mark, base
            if base in includes and k.value == "file" and isinstance(v, yaml.ScalarNode):
                base = re.sub(r"[^A-Za-z0-9_.-]", "_", Path(v.value).stem) or base
    return None, key.start_mark, base


def _locate(
    fields: dict[str, Entry], loc: tuple[int | str, ...], owner: yaml.Node, key: bool
) -> tuple[yaml.Mark, str]:
    """Mark of the YAML node a pydantic error location points at, and its dotted name."""
    if not loc or str(loc[0]) not in fields:
        return owner.start_mark, ""
    first = fields[str(loc[0])]
    steps = [first, *walk(first[1], loc[1:])]
    knode, node = steps[-1]
    target = knode if key and knode is not None else node
    return target.start_mark, ".".join(str(part) for part in loc[: len(steps)])
