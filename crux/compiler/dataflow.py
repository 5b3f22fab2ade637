"""Ports in the compiler: a leaf's `ports:` remapping checked and bound, and the dataflow
check `crux validate` runs on a compiled tree.

The check proves that every required input is written before it is read, on every path a
run can take: each construct's `Flow` (`behaviours.ports`) says which keys its children
have written for sure when each child starts and when it returns SUCCESS or FAILURE; a leaf
has written its outputs when it succeeds. Writes from an earlier run of a loop are not
counted (the first pass reads without them). Only a read that some path reaches unwritten
is reported, at the reading node, naming the leaves that would write the key.
"""

from __future__ import annotations

import re
import uuid
from collections.abc import Iterable

import yaml
from py_trees.behaviour import Behaviour
from pydantic import BaseModel

from behaviours.basic import KEY_PATTERN
from behaviours.leaf import LeafConfig
from behaviours.ports import Bound, Input, Outcome, Port, Written, bind, matches, writer_pattern
from behaviours.registry import LeafSpec, Registry
from crux.compiler import values
from crux.compiler.build import Build, Entry, NodeInfo, Site
from crux.problems import Problem, Problems, did_you_mean, echo
from crux.yaml_source import kind

BRACED = re.compile(r"^\{(.*)\}$")
KEY = re.compile(KEY_PATTERN)
# Keys the tree may read that nothing in it writes. The runner writes nothing before the
# first tick (its robot events, `/<source>/<kind>`, come only when they happen), nor does the
# task: the collector's scene reset is a leaf (`reset_scene`). Empty until something is.
OUTSIDE: frozenset[str] = frozenset()


def bound_ports(
    b: Build, spec: LeafSpec, config: LeafConfig, entry: Entry | None, at: Site
) -> tuple[Bound, ...] | None:
    """The leaf's ports with their keys, after its `ports:` mapping (None: a problem)."""
    ports = spec.cls.ports_of(config)
    remap: dict[str, str] = {}
    if entry is not None and not _remapping(b, spec.name, ports, entry, at, remap):
        return None
    return bind(ports, config, remap)


def _remapping(
    b: Build, typ: str, ports: tuple[Port, ...], entry: Entry, at: Site, remap: dict[str, str]
) -> bool:
    """Read `ports: {PORT: "{key}"}` into `remap`; False after reporting a problem."""
    knode, vnode = entry
    if not isinstance(vnode, yaml.MappingNode):
        b.problems.at(
            at.file,
            vnode.start_mark,
            f"`ports` maps port names to blackboard keys, found {kind(vnode)}",
            at.path,
            'write ports: {PORT: "{key}"}',
        )
        return False
    by_name = {p.name: p for p in ports}
    ok = True
    for pk, pv in vnode.value:
        name = pk.value
        port = by_name.get(name)
        if port is None:
            hint = (
                did_you_mean(name, list(by_name))
                if by_name
                else f"'{typ}' reads and writes no blackboard key"
            )
            b.problems.at(
                at.file, pk.start_mark, f"unknown port {echo(name)} for '{typ}'", at.path, hint
            )
            ok = False
            continue
        if not port.remappable:
            why = "one key per object" if "*" in port.key else "the key its text names"
            b.problems.at(
                at.file,
                pk.start_mark,
                f"port '{name}' of '{typ}' cannot be remapped: it {port.direction}s {why}",
                at.path,
            )
            ok = False
            continue
        key, resolved = values.value(b, pv, at)
        if not resolved:
            ok = False
            continue
        braced = BRACED.match(key) if isinstance(key, str) else None
        if braced is None or not KEY.match(braced[1]):
            shown = echo(key) if isinstance(key, str) else f"a {type(key).__name__}"
            b.problems.at(
                at.file,
                pv.start_mark,
                f"port '{name}' of '{typ}' is remapped to {shown}, not a blackboard key in braces",
                at.path,
                'write "{key}", the key made of identifiers separated by "/", e.g. '
                '"{target_pose}" or "{/objects/hole/pose}"',
            )
            ok = False
            continue
        remap[name] = braced[1]
    return ok


def construct_reads(config: BaseModel) -> tuple[Bound, ...]:
    """A construct's own reads (a precondition's keys, a switch's variable) as inputs."""
    reads = getattr(config, "reads", None)
    found = reads() if callable(reads) else []
    return bind([Input(param, key) for param, key in found], config, {})


def check(
    root: Behaviour,
    nodes: dict[uuid.UUID, NodeInfo],
    registry: Registry,
    outside: Iterable[str] = OUTSIDE,
) -> list[Problem]:
    """Every required input some path reads before it is written (see the module doc)."""
    problems = Problems()
    seen: set[tuple[str, str]] = set()
    writers = _writers(root, nodes)

    def visit(node: Behaviour, written: Written) -> Outcome:
        info = nodes[node.id]
        for b in info.ports:
            if b.port.direction != "input" or not b.port.required:
                continue
            if any(matches(w, b.key) for w in written) or (info.path, b.key) in seen:
                continue
            seen.add((info.path, b.key))
            problems.append(_unwritten(info, b, writers, registry))
        construct = registry.construct(info.type)
        if construct is None:  # a leaf: its outputs are written once it succeeds
            done = frozenset(b.key for b in info.ports if b.port.set_on_success)
            return Outcome(written | done, written)
        kids = node.children
        flow = construct.flow
        if flow is None:  # nothing known: each child on its own, nothing passed on
            for kid in kids:
                visit(kid, written)
            return Outcome(written, written)
        return flow(info.config, len(kids), lambda i, w: visit(kids[i], w), written)

    visit(root, frozenset(outside))
    return sorted(problems, key=lambda p: (p.file, p.line, p.col))


def _writers(root: Behaviour, nodes: dict[uuid.UUID, NodeInfo]) -> dict[str, list[str]]:
    """Key -> the paths of the nodes of this tree that write it."""
    found: dict[str, list[str]] = {}
    for node in root.iterate():
        info = nodes[node.id]
        for b in info.ports:
            if b.port.direction == "output":
                found.setdefault(b.key, []).append(info.path)
    return found


def _unwritten(
    info: NodeInfo, b: Bound, writers: dict[str, list[str]], registry: Registry
) -> Problem:
    """The problem of `info` reading `b.key` unwritten, with who could write it."""
    here = sorted({p for key, paths in writers.items() if matches(key, b.key) for p in paths})
    if here:
        hint = f"written by {', '.join(here)}, but not on every path before this read"
    else:
        leaves = sorted(
            f"{spec.name} ({p.name})"
            for spec in registry
            if isinstance(spec, LeafSpec)
            for p in spec.cls.ports
            if p.direction == "output" and matches(writer_pattern(p.key), b.key)
        )
        hint = (
            f"nothing in the tree writes it; {' or '.join(leaves)} would, run before it"
            if leaves
            else "nothing in the tree writes it: set it first (set, script)"
        )
    via = f"port '{b.port.name}'" + (f" remapped from {b.default}" if b.remapped else "")
    message = f"'{info.type}' reads {b.key} ({via}) before it is written on some path"
    return Problem(info.file, info.line, info.col, message, info.path, hint)
