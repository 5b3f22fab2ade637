"""Reading tree sources: a file's header (`tree`, `description`, `params`, `root`), its
declared params bound to the values given, names, and where an include's `file` leads.

Includes stay inside the project: the folder of the tree file given to `compile_tree`, with
its subfolders, and for a variant's substitutions also the variant file's folder. A subtree
`file` that is absolute or resolves (`..`, symlinks) outside it is refused at the include's
own line, so no file elsewhere is read or quoted; so is one whose name does not end in
`.yaml` / `.yml` (a tree file), so no other file of the project is read and quoted either.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import yaml

from crux.compiler.build import Build, Entry, Origin, Site
from crux.compiler.values import origin, value
from crux.problems import did_you_mean, echo
from crux.references import Scope
from crux.yaml_source import STR, items, kind, long_name

HEADER_KEYS = ("tree", "description", "params", "root")
TREE_SUFFIXES = (".yaml", ".yml")  # an include names a tree file, never any other file
# Node names become path segments (`main/retry/grasp`) and Graphviz ids: keep them plain.
NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*\Z")
NAME_USE = {"name": "it is part of node paths", "tree": "it names the tree in traces and pages"}
PARAM_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")  # ASCII only: no look-alike letters
PARAM_KEYS = ("default", "description")
Spec = dict[str, tuple[yaml.Node, yaml.Node | None]]  # param -> (key node, default node)
Ref = tuple[str, yaml.Mark, str]  # an include as the includer wrote it: file, mark, path


def header(
    b: Build, node: yaml.Node, file: str
) -> tuple[str | None, Spec, yaml.Node | None] | None:
    """(`tree:` name, declared params, root node) of a composed tree file; None if unusable."""
    if not isinstance(node, yaml.MappingNode):
        b.problems.at(
            file, node.start_mark, f"a tree file is a mapping with `root:`, found {kind(node)}"
        )
        return None
    fields = {key: (knode, vnode) for key, knode, vnode in items(node)}
    for key, (knode, _v) in fields.items():
        if key in HEADER_KEYS:
            continue
        if key in b.types:
            b.problems.at(
                file,
                knode.start_mark,
                f"node '{key}' at the top level",
                hint="put it under root:",
            )
        else:
            hint = did_you_mean(key, HEADER_KEYS)
            b.problems.at(file, knode.start_mark, f"unknown top-level key {echo(key)}", hint=hint)
    name: str | None = None
    for key in ("tree", "description"):
        if key in fields:
            vnode = fields[key][1]
            if not (isinstance(vnode, yaml.ScalarNode) and vnode.tag == STR and vnode.value):
                b.problems.at(file, vnode.start_mark, f"`{key}` must be a non-empty string")
            elif key == "tree":
                name = vnode.value
                check_name(b, vnode, file, "", what="tree")
    spec: Spec = {}
    if "params" in fields:
        spec = param_spec(b, fields["params"][1], file)
    if "root" not in fields:
        b.problems.at(file, node.start_mark, "tree file has no `root:` node")
        return name, spec, None
    return name, spec, fields["root"][1]


def param_spec(b: Build, node: yaml.Node, file: str) -> Spec:
    """The params a tree file declares, with their default nodes (None: required)."""
    spec: Spec = {}
    if is_null(node):
        return spec
    if not isinstance(node, yaml.MappingNode):
        b.problems.at(file, node.start_mark, f"`params` must be a mapping, found {kind(node)}")
        return spec
    for pname, knode, vnode in items(node):
        if not PARAM_NAME.match(pname):  # too long a key: reported by yaml_source
            b.problems.at(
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
                    b.problems.at(
                        file,
                        k2.start_mark,
                        f"unknown key {echo(key)} in param '{pname}'",
                        hint=hint,
                    )
        elif not is_null(vnode):
            b.problems.at(
                file,
                vnode.start_mark,
                f"param '{pname}' is declared with {kind(vnode)}",
                hint=f"write {pname}: {{default: ...}} (or null when required)",
            )
        spec[pname] = (knode, default)
    return spec


def bind_params(
    b: Build,
    spec: Spec,
    shown: str,
    given: dict[str, Any],
    given_marks: dict[str, yaml.Mark],
    ref: Ref | None,
    origins: dict[str, Origin],
) -> tuple[dict[str, Any], dict[str, Origin]]:
    """(values, where each was written) of the params of file `shown`: those `given` by the
    includer `ref` (or the user) at `origins`, else their defaults."""
    params: dict[str, Any] = {}
    here: dict[str, Origin] = {}
    task_scope = Site(shown, Scope(b.task, {}, b.task_file), "")
    for pname, (knode, default) in spec.items():
        if pname in given:
            params[pname] = given[pname]
            if pname in origins:
                here[pname] = origins[pname]
        elif default is not None:
            params[pname] = value(b, default, task_scope)[0]
            here[pname] = (shown, default.start_mark)
        elif ref is not None:
            rfile, rmark, rpath = ref
            b.problems.at(rfile, rmark, f"subtree {shown} needs param {echo(pname)}", rpath)
        else:
            b.problems.at(
                shown,
                knode.start_mark,
                f"param '{pname}' has no default and no value was given",
                hint="give it a default",
            )
    for pname in given:
        if pname not in spec:
            where = ref[0] if ref else shown
            b.problems.at(
                where,
                given_marks.get(pname),
                f"{shown} declares no param {echo(pname)}",
                ref[2] if ref else "",
                did_you_mean(pname, spec),
            )
    return params, here


def check_name(b: Build, node: yaml.Node, file: str, path: str, what: str = "name") -> None:
    """A node's `name` (or the file's `tree:` name): short, and safe in paths and pages."""
    too_long = long_name(node.value) if isinstance(node, yaml.ScalarNode) else None
    if too_long is not None:
        b.problems.at(file, node.start_mark, f"`{what}` {too_long}", path)
    elif not valid_name(node):
        b.problems.at(
            file,
            node.start_mark,
            f"`{what}` must be letters, digits, '_', '-' or '.' ({NAME_USE[what]}); "
            f"found {kind(node)}",
            path,
        )


def include_target(
    b: Build, typ: str, fields: dict[str, Entry], at: Site, key_node: yaml.Node
) -> tuple[yaml.ScalarNode, Path, str] | None:
    """(`file` node, resolved path, path shown) of the tree file an include names; None with
    a problem when it names none, leaves the project, is no tree file, cycles or is missing."""
    file, path = at.file, at.path
    entry = fields.get("file")
    if entry is None:
        b.problems.at(file, key_node.start_mark, f"'{typ}' needs a `file`", path)
        return None
    fnode = entry[1]
    if not (isinstance(fnode, yaml.ScalarNode) and fnode.tag == STR and fnode.value):
        b.problems.at(file, fnode.start_mark, "`file` must be a path (a string)", path)
        return None
    here = b.stack[-1][0]  # the file being compiled
    written = here.parent / fnode.value
    real = written if "\0" in fnode.value else written.resolve()  # NUL: no such path
    outside = "" if real is written else _outside(b, fnode.value, real)
    if outside:
        b.problems.at(file, fnode.start_mark, outside, path, "keep subtrees in the project")
        return None
    if real is written or {written.suffix, real.suffix} - set(TREE_SUFFIXES):
        b.problems.at(
            file,
            fnode.start_mark,
            f"subtree file {echo(fnode.value)} is not a tree file (a tree file's name "
            f"ends in {' or '.join(TREE_SUFFIXES)})",
            path,
            "a subtree is another tree's YAML file; no other file is read",
        )
        return None
    shown = os.path.normpath(os.path.join(os.path.dirname(file), fnode.value))
    chain = [s for r, s in b.stack]
    if real in [r for r, _s in b.stack]:
        start = [r for r, _s in b.stack].index(real)
        cycle = " -> ".join([*chain[start:], shown])
        b.problems.at(file, fnode.start_mark, f"include cycle: {cycle}", path)
        return None
    if not real.is_file():
        near = [p.stem for p in real.parent.glob("*.yaml")] if real.parent.is_dir() else []
        b.problems.at(
            file,
            fnode.start_mark,
            f"no such tree file {echo(fnode.value)} (looked for {shown})",
            path,
            did_you_mean(real.stem, near),
        )
        return None
    return fnode, real, shown


def include_params(
    b: Build, fields: dict[str, Entry], at: Site
) -> tuple[dict[str, Any], dict[str, yaml.Mark], dict[str, Origin]] | None:
    """(values, key marks, origins) of the `params:` an include passes; None with a problem
    when it is not a mapping."""
    given: dict[str, Any] = {}
    marks: dict[str, yaml.Mark] = {}
    origins: dict[str, Origin] = {}
    pentry = fields.get("params")
    if pentry is not None and not is_null(pentry[1]):
        pnode = pentry[1]
        if not isinstance(pnode, yaml.MappingNode):
            b.problems.at(
                at.file,
                pnode.start_mark,
                f"`params` must be a mapping, found {kind(pnode)}",
                at.path,
            )
            return None
        for key, knode, vnode in items(pnode):
            given[key] = value(b, vnode, at)[0]
            marks[key] = knode.start_mark
            origins[key] = origin(b, vnode, at.file)[:2]
    return given, marks, origins


def _outside(b: Build, text: str, real: Path) -> str:
    """Why the include `text` (resolved to `real`) leaves the project; '' when it stays."""
    if Path(text).is_absolute():
        return f"subtree file {echo(text)} is an absolute path: write it relative to this file"
    if any(real.is_relative_to(root) for root in b.roots):
        return ""
    return (
        f"subtree file {echo(text)} is outside the project {echo(str(b.roots[0]))}: "
        "includes stay in the folder of the tree given to crux (or of the variant)"
    )


def valid_name(node: yaml.Node) -> bool:
    return isinstance(node, yaml.ScalarNode) and node.tag == STR and bool(NAME.match(node.value))


def is_null(node: yaml.Node) -> bool:
    return isinstance(node, yaml.ScalarNode) and node.tag.endswith(":null")
