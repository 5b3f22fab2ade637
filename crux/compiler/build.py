"""What one compilation shares (`Build`) and where a node is compiled (`Site`).

`Build` is the mutable state of one `compile_tree` call: the registry and task it checks
against, the problems found, the nodes built, the files on the include stack and the
variant's substitution bookkeeping. `Site` is what each node passes down to its children:
the file shown in messages, the scope its references resolve in and its node path.
"""

from __future__ import annotations

import uuid
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from py_trees.behaviour import Behaviour
from pydantic import BaseModel

from behaviours.context import RunContext
from behaviours.ports import Bound
from behaviours.registry import Registry
from crux.problems import Problems
from crux.references import Scope
from crux.variants import Rule, Variant

Entry = tuple[yaml.Node | None, yaml.Node]  # (key node, value node) of one field
Origin = tuple[str, yaml.Mark]  # where a tree param's value was written: file, mark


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
    ports: tuple[Bound, ...] = ()  # the keys it reads and writes (behaviours.ports)
    config: BaseModel | None = field(default=None, compare=False, repr=False)  # validated


@dataclass(frozen=True)
class Site:
    """Where a node is compiled: `file` (as shown in messages), the `scope` its references
    resolve in, and `path`, its node path (its parent's while the node is being named)."""

    file: str
    scope: Scope
    path: str

    def child(self, name: str) -> Site:
        """The site of the child `name` of the node at `path`."""
        return Site(self.file, self.scope, f"{self.path}/{name}" if self.path else name)


@dataclass
class Build:
    """The state of one compilation."""

    registry: Registry
    context: RunContext
    task: Mapping[str, Any] | None
    task_file: str
    variant: Variant | None = None
    problems: Problems = field(default_factory=Problems)
    nodes: dict[uuid.UUID, NodeInfo] = field(default_factory=dict)
    files: list[str] = field(default_factory=list)
    stack: list[tuple[Path, str]] = field(default_factory=list)  # files compiling (real, shown)
    roots: list[Path] = field(default_factory=list)  # the project: where includes may resolve
    origins: list[dict[str, Origin]] = field(default_factory=list)  # per file on the stack
    named: set[tuple[str, int, int, str]] = field(default_factory=set)  # reported once
    used: set[str] = field(default_factory=set)  # patterns of the rules that replaced a node
    paths: list[str] = field(default_factory=list)  # every node path met, built or not
    substituting: bool = False  # inside a replacement: rules do not apply again
    refused: frozenset[str] = frozenset()  # patterns matching the root: not applied
    types: list[str] = field(init=False)  # every node type, for did-you-mean
    slot_keys: set[str] = field(init=False)  # keys that hold child nodes in some construct
    includes: set[str] = field(init=False)  # the constructs that include a tree file

    def __post_init__(self) -> None:
        constructs = self.registry.constructs()
        self.types = self.registry.names()
        self.slot_keys = {slot.key for c in constructs for slot in c.slots}
        self.includes = {c.name for c in constructs if c.include}

    def rule_at(self, path: str) -> Rule | None:
        """The variant's rule for the node at `path` (none inside a replacement)."""
        if self.variant is None or self.substituting:
            return None
        return self.variant.rule_for(path, self.refused)

    def record(
        self,
        behaviour: Behaviour,
        path: str,
        typ: str,
        file: str,
        key: yaml.Node,
        config: BaseModel,
        ports: tuple[Bound, ...] = (),
    ) -> None:
        """Remember where `behaviour` came from (`CompiledTree.nodes`)."""
        mark = key.start_mark
        params = config.model_dump(exclude_defaults=True)
        line, col = mark.line + 1, mark.column + 1
        self.nodes[behaviour.id] = NodeInfo(path, typ, file, line, col, params, "", ports, config)
