"""Compile YAML tree files into py_trees trees; every problem is collected before failing.

Grammar (documented for authors in docs/trees.md):

    tree: NAME                 # optional, defaults to the file stem
    description: TEXT          # optional
    params: {P: {default: V, description: TEXT}, ...}   # no default = required
    root: NODE

    NODE := {TYPE: {name: N, PARAM: VALUE, ..., SLOT: NODE | [NODE...]}}
          | {COMPOSITE: [NODE...]}            # shorthand for its one list slot
          | TYPE                              # a leaf without params

TYPE is a name in the node registry (`behaviours.registry`: constructs and leaves); a
construct's SLOTs are its declared children (`children`, `child`, `condition`, ...).
`compile_tree` raises `TreeInvalid` with all problems, or returns a `CompiledTree` whose
nodes map back to file and line. By concern: `sources` reads files, headers, params and
includes; `nodes` builds leaves and constructs; `values` validates params and locates their
problems; `build` holds one compilation's state and the `Site` each node passes down;
`dataflow` binds the leaves' ports and checks that every input is written before it is read.
"""

from __future__ import annotations

import uuid
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from py_trees.behaviour import Behaviour

from behaviours.context import RunContext
from behaviours.leaf import Leaf
from behaviours.registry import Registry, load_registry
from crux.compiler import dataflow
from crux.compiler.build import Build, NodeInfo
from crux.compiler.nodes import tree_file
from crux.problems import Problem, TreeInvalid, did_you_mean
from crux.variants import Variant, unmatched, whole_tree

__all__ = ["CompiledTree", "NodeInfo", "compile_tree", "validate_tree"]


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
    b = Build(registry or load_registry(), context, task, task_file, variant)
    b.roots = [Path(file).resolve().parent]
    if variant is not None:
        b.roots.append(Path(variant.file).resolve().parent)
    name, root = tree_file(b, Path(file).resolve(), str(file), dict(params or {}), {}, None, "", {})
    if variant is not None:
        unmatched(variant, b.paths, b.used, b.problems)
        whole_tree(variant, b.paths, b.refused, b.problems)
    b.problems.raise_if_any()
    assert root is not None and name is not None  # no problems means a root was built
    label = variant.name if variant is not None else ""
    return CompiledTree(name, root, context, b.nodes, b.files, label)


def validate_tree(file: str | Path, *, flow: bool = True, **kwargs: Any) -> list[Problem]:
    """Every problem in `file` (empty when valid); same arguments as `compile_tree`. With
    `flow`, a tree that compiles is also checked for inputs read before they are written
    (a run would fail there, so `crux validate` says so; `compile_tree` leaves it be)."""
    try:
        tree = compile_tree(file, **kwargs)
    except TreeInvalid as err:
        return err.problems
    if not flow:
        return []
    return dataflow.check(tree.root, tree.nodes, kwargs.get("registry") or load_registry())
