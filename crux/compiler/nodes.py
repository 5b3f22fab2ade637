"""Building nodes: a tree file's root and, below it, every leaf and construct.

Every node gets a path (`main/retry/grasp`), from its `name` or its type (numbered when
siblings share a type); sibling paths must be unique. A construct's children are read from
its slots (`behaviours.registry.Children` / `Child`); a variant's substitution rule
compiles its node in place of the one at a matching path.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import replace
from pathlib import Path
from typing import Any

import yaml
from py_trees.behaviour import Behaviour
from pydantic import ValidationError

from behaviours.registry import Children, Construct, ConstructConfig
from crux.compiler import dataflow, sources, values
from crux.compiler.build import Build, Entry, Origin, Site
from crux.problems import did_you_mean, echo
from crux.references import UNRESOLVED, Scope
from crux.variants import Rule, root_rules
from crux.yaml_source import STR, compose_file, items, kind

MISSPELT = {"children": "child", "child": "children"}  # a slot's key -> its usual mistake


def tree_file(
    b: Build,
    real: Path,
    shown: str,
    given: dict[str, Any],
    given_marks: dict[str, yaml.Mark],
    ref: sources.Ref | None,
    parent: str,
    origins: dict[str, Origin],
) -> tuple[str | None, Behaviour | None]:
    """Compile one tree file with parameter values `given` by the includer (or the user);
    `origins` says where the includer wrote each of them."""
    node = compose_file(real, shown, b.problems)
    if node is None:
        return None, None
    b.files.append(shown)
    header = sources.header(b, node, shown)
    if header is None:
        return None, None
    name, spec, root = header
    params, here = sources.bind_params(b, spec, shown, given, given_marks, ref, origins)
    if root is None:
        return name, None
    b.stack.append((real, shown))
    b.origins.append(here)
    at = Site(shown, Scope(b.task, params, b.task_file), parent)
    behaviour = node_at(b, root, at, child_names(b, [root], at)[0])
    b.origins.pop()
    b.stack.pop()
    return name or real.stem, behaviour


def child_names(b: Build, kids: list[yaml.Node], parent: Site) -> list[str]:
    """Names of sibling nodes: explicit `name`, else the type (numbered when repeated)."""
    peeks = [_peek(k, b.includes) for k in kids]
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
            b.problems.at(
                parent.file,
                mark,
                f"duplicate node name {echo(n)} (first on line {first[n].line + 1})",
                parent.child(n).path,
                "sibling paths must be unique: give each a distinct `name`",
            )
        else:
            first[n] = mark
    return names


def node_at(b: Build, node: yaml.Node, parent: Site, name: str) -> Behaviour | None:
    """Build `node`, the child `name` of the node at `parent` (its path '' at the root)."""
    at = parent.child(name)
    file, path = at.file, at.path
    b.paths.append(path)
    if not parent.path and b.variant is not None:  # the tree's root is never substituted
        b.refused = root_rules(b.variant, path, b.problems)
        b.used |= b.refused
    rule = b.rule_at(path) if parent.path else None
    if rule is not None:
        return _substitute(b, rule, node, parent, name)
    if isinstance(node, yaml.ScalarNode) and node.tag == STR and node.value:
        typ, key_node, value = node.value, node, None
    elif isinstance(node, yaml.MappingNode) and len(node.value) == 1:
        key_node, value = node.value[0]
        typ = key_node.value
    else:
        found = (
            ", ".join(k.value for k, _v in node.value) if isinstance(node, yaml.MappingNode) else ""
        )
        hint = "indent the params under the type key" if found else ""
        empty = isinstance(node, yaml.MappingNode) and not node.value
        what = f"keys {found}" if found else "an empty mapping" if empty else kind(node)
        b.problems.at(
            file,
            node.start_mark,
            f"a node is a mapping with one key, its type; found {what}",
            path,
            hint,
        )
        return None
    construct = b.registry.construct(typ)
    spec = b.registry.leaf(typ)
    if construct is None and spec is None:
        b.problems.at(
            file,
            key_node.start_mark,
            f"unknown node type {echo(typ)}",
            path,
            did_you_mean(typ, b.types),
        )
        _salvage(b, value, at)
        return None
    list_slot = construct.list_slot if construct is not None else None
    fields = _fields(b, value, at, typ, list_slot.key if list_slot is not None else None)
    if fields is None:
        return None
    if "name" in fields:
        sources.check_name(b, fields.pop("name")[1], file, path)
    if construct is not None:
        return _construct(b, construct, name, fields, at, key_node)
    assert spec is not None
    remap = fields.pop("ports", None)
    config = values.config(b, spec.config, fields, at, key_node, typ, ("ports",))
    if config is None:
        return None
    ports = dataflow.bound_ports(b, spec, config, remap, at)
    if ports is None:
        return None
    try:
        behaviour = spec.cls(name, config, b.context)
    except Exception as err:  # a leaf's own checks in __init__: report, don't crash
        b.problems.at(file, key_node.start_mark, f"'{typ}' cannot be built: {err}", path)
        return None
    behaviour.path = path
    behaviour.bind(ports)
    b.record(behaviour, path, typ, file, key_node, config, ports)
    return behaviour


def _leaf_slot(
    b: Build, typ: str, key: str, node: yaml.Node, file: str, child: str, path: str
) -> bool:
    """A leaf-only slot's node (a guard's condition, at path `child`) is a leaf, as written and
    as a variant's substitution would replace it: a construct is a problem there."""
    rule = b.rule_at(child)
    if rule is not None and b.variant is not None:
        node, file = rule.node, b.variant.file
    found = _type_of(node)
    if b.registry.construct(found) is None:
        return True
    if rule is not None:
        b.used.add(rule.pattern)  # it matched; the problem is what it puts there
    by = f" (put there by the substitution '{rule.pattern}')" if rule is not None else ""
    b.problems.at(
        file,
        node.start_mark,
        f"a {typ}'s {key} must be a leaf, found '{found}'{by}",
        path,
        "use a condition leaf such as check",
    )
    return False


def _substitute(
    b: Build, rule: Rule, original: yaml.Node, parent: Site, name: str
) -> Behaviour | None:
    """Compile the variant's node in place of `original`, under the same path and scope."""
    assert b.variant is not None
    b.used.add(rule.pattern)
    shown = b.variant.file
    b.substituting = True
    b.stack.append((Path(shown).resolve(), shown))  # its subtree files are relative to it
    behaviour = node_at(b, rule.node, replace(parent, file=shown), name)
    b.stack.pop()
    b.substituting = False
    if behaviour is not None:
        was = "node"
        if isinstance(original, yaml.ScalarNode):
            was = original.value
        elif isinstance(original, yaml.MappingNode) and len(original.value) == 1:
            was = original.value[0][0].value
        b.nodes[behaviour.id] = replace(b.nodes[behaviour.id], replaced=was)
    return behaviour


def _fields(
    b: Build, value: yaml.Node | None, at: Site, typ: str, list_key: str | None
) -> dict[str, Entry] | None:
    """The node's keys; a list is the `list_key` slot's nodes (`{sequence: [...]}`)."""
    if value is None or sources.is_null(value):
        return {}
    if isinstance(value, yaml.SequenceNode) and list_key is not None:
        return {list_key: (None, value)}
    if isinstance(value, yaml.MappingNode):
        return {key: (knode, vnode) for key, knode, vnode in items(value)}
    b.problems.at(
        at.file,
        value.start_mark,
        f"'{typ}' takes a mapping of params, found {kind(value)}",
        at.path,
    )
    return None


def _salvage(b: Build, value: yaml.Node | None, at: Site) -> None:
    """Check the children of an unknown node too, so one typo does not hide the rest."""
    kids: list[yaml.Node] = []
    if isinstance(value, yaml.SequenceNode):
        kids = list(value.value)
    elif isinstance(value, yaml.MappingNode):
        for key, _k, v in items(value):
            if key in b.slot_keys:
                kids += v.value if isinstance(v, yaml.SequenceNode) else [v]
    for kid, n in zip(kids, child_names(b, kids, at), strict=True):
        node_at(b, kid, at, n)


def _construct(
    b: Build, c: Construct, name: str, fields: dict[str, Entry], at: Site, key_node: yaml.Node
) -> Behaviour | None:
    """Build construct `c`: its params, then the nodes of its slots in order."""
    typ, file, path = c.name, at.file, at.path
    if c.include:
        return _include(b, c, name, fields, at, key_node)
    structural = tuple(slot.key for slot in c.slots)
    params = {k: v for k, v in fields.items() if k not in structural}
    for slot in c.slots:
        wrong = MISSPELT.get(slot.key)
        if wrong is not None and wrong in params:
            knode = params.pop(wrong)[0]
            what = "a list of nodes" if isinstance(slot, Children) else "exactly one node"
            b.problems.at(
                file,
                knode.start_mark if knode else None,
                f"'{typ}' takes `{slot.key}` ({what}), not `{wrong}`",
                path,
                f"rename `{wrong}` to `{slot.key}`",
            )
    config = values.config(b, c.config, params, at, key_node, typ, structural)
    kid_nodes: list[yaml.Node] = []
    leaf_only: list[str] = []  # per child: its slot's key when only a leaf fits there
    ok = True
    for slot in c.slots:
        entry = fields.get(slot.key)
        if isinstance(slot, Children):
            if entry is None:
                b.problems.at(file, key_node.start_mark, f"'{typ}' needs `{slot.key}`", path)
                ok = False
            elif not isinstance(entry[1], yaml.SequenceNode):
                msg = f"`{slot.key}` must be a list of nodes, found {kind(entry[1])}"
                b.problems.at(file, entry[1].start_mark, msg, path)
                ok = False
            elif (count := slot.count_problem(typ, len(entry[1].value))) is not None:
                b.problems.at(file, entry[1].start_mark, count, path)
                ok = False
            else:
                kid_nodes += entry[1].value
                leaf_only += [""] * len(entry[1].value)
        elif entry is None:
            b.problems.at(file, key_node.start_mark, f"'{typ}' needs a `{slot.key}`", path)
            ok = False
        elif isinstance(entry[1], yaml.SequenceNode):
            n = len(entry[1].value)
            b.problems.at(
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
    names = child_names(b, kid_nodes, at)
    if ok:  # a child that is not a leaf where one must be is not compiled: its own
        keep = [  # problems would only bury this one
            i
            for i, key in enumerate(leaf_only)
            if not key or _leaf_slot(b, typ, key, kid_nodes[i], file, at.child(names[i]).path, path)
        ]
        ok = len(keep) == len(kid_nodes)
        kid_nodes, names = [kid_nodes[i] for i in keep], [names[i] for i in keep]
    kids = [node_at(b, k, at, n) for k, n in zip(kid_nodes, names, strict=True)]
    if config is not None and kid_nodes:
        for key, message in config.child_problems(len(kid_nodes)):
            b.problems.at(file, _field_mark(fields, key, key_node), message, path)
            ok = False
    built = [k for k in kids if k is not None]
    if not ok or config is None or len(built) < len(kids):
        return None
    behaviour = c.build(name, config, built, b.context)
    b.record(behaviour, path, typ, file, key_node, config, dataflow.construct_reads(config))
    return behaviour


def _include(
    b: Build, c: Construct, name: str, fields: dict[str, Entry], at: Site, key_node: yaml.Node
) -> Behaviour | None:
    """Build an include: the tree file it names, compiled with the params it passes."""
    allowed = list(c.config.model_fields)  # `file` and `params`
    for key, (knode, _v) in fields.items():
        if key not in allowed:
            hint = did_you_mean(key, allowed)
            b.problems.at(
                at.file,
                values.mark_of(knode),
                f"unknown key {echo(key)} for '{c.name}'",
                at.path,
                hint,
            )
    target = sources.include_target(b, c.name, fields, at, key_node)
    if target is None:
        return None
    fnode, real, shown = target
    passed = sources.include_params(b, fields, at)
    if passed is None:
        return None
    given, marks, origins = passed
    config = _include_config(b, c, fnode.value, given, fields, at, key_node)
    _name, child = tree_file(
        b, real, shown, given, marks, (at.file, key_node.start_mark, at.path), at.path, origins
    )
    if child is None or config is None:
        return None
    behaviour = c.build(name, config, [child], b.context)
    b.record(behaviour, at.path, c.name, at.file, key_node, config)
    return behaviour


def _include_config(
    b: Build,
    c: Construct,
    text: str,
    given: dict[str, Any],
    fields: dict[str, Entry],
    at: Site,
    key_node: yaml.Node,
) -> ConstructConfig | None:
    """The include's validated config (NaN or inf passed as a param is reported here);
    params whose references failed are left out: they are reported already."""
    params = {k: v for k, v in given.items() if v is not UNRESOLVED}
    try:
        return c.config.model_validate({"file": text, "params": params})
    except ValidationError as err:
        values.report(b, err, fields, set(), at, key_node, c.name, c.config)
        return None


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
        plain = node.tag == STR and sources.NAME.match(node.value)
        return None, node.start_mark, node.value if plain else "node"
    if not (isinstance(node, yaml.MappingNode) and len(node.value) == 1):
        return None, node.start_mark, "node"
    key, value = node.value[0]
    base = key.value
    if isinstance(value, yaml.MappingNode):
        for k, v in value.value:
            if k.value == "name" and sources.valid_name(v):
                return v.value, v.start_mark, base
            if base in includes and k.value == "file" and isinstance(v, yaml.ScalarNode):
                base = re.sub(r"[^A-Za-z0-9_.-]", "_", Path(v.value).stem) or base
    return None, key.start_mark, base
