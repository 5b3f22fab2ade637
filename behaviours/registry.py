"""The node registry: YAML leaf names -> leaf classes with their pydantic configs.

Leaves register with the `@leaf("name")` decorator. The project's own leaf modules are listed
in `PROJECT_MODULES`; other distributions add leaves through the entry-point group
`crux.behaviours`, whose value is either a module (importing it runs its `@leaf` decorators)
or a callable taking the `Registry` (it calls `registry.add`). Nothing is ever imported by a
name written in a tree file: a tree can only name what is registered here.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import TypeVar

from behaviours.leaf import Leaf, LeafConfig

ENTRY_POINT_GROUP = "crux.behaviours"
# Modules of this repository that define leaves; later issues append theirs.
PROJECT_MODULES: tuple[str, ...] = (
    "behaviours.basic",
    "behaviours.collection",
    "behaviours.learned",
    "behaviours.manipulation",
    "behaviours.perception",
)
# Words the tree language uses for composites, decorators and includes; never leaf names.
RESERVED: frozenset[str] = frozenset(
    {
        "sequence",
        "sequence_with_memory",
        "reactive_sequence",
        "fallback",
        "reactive_fallback",
        "parallel",
        "parallel_all",
        "reactive_parallel",
        "retry",
        "timeout",
        "repeat",
        "inverter",
        "guard",
        "record",
        "subtree",
    }
)


class RegistryError(Exception):
    """A leaf cannot be registered (bad name, bad config class, name taken)."""


@dataclass(frozen=True)
class LeafSpec:
    """One registered leaf type."""

    name: str
    cls: type[Leaf]
    origin: str  # module or entry point it came from, for error messages

    @property
    def config(self) -> type[LeafConfig]:
        return self.cls.Config

    @property
    def summary(self) -> str:
        """First line of the class docstring, shown in the schema and in `crux show`."""
        doc = inspect.getdoc(self.cls) or ""
        return doc.splitlines()[0] if doc else ""


class Registry:
    """Leaf types by YAML name."""

    def __init__(self) -> None:
        self._specs: dict[str, LeafSpec] = {}

    def add(self, name: str, cls: type[Leaf], origin: str = "") -> None:
        """Register `cls` under `name`; re-registering the same class is a no-op."""
        if not name.isidentifier() or name in RESERVED:
            raise RegistryError(f"'{name}' cannot name a leaf (reserved or not an identifier)")
        if not (isinstance(cls, type) and issubclass(cls, Leaf)):
            raise RegistryError(f"leaf '{name}': {cls!r} is not a behaviours.leaf.Leaf subclass")
        config = cls.Config
        if not (isinstance(config, type) and issubclass(config, LeafConfig)):
            raise RegistryError(f"leaf '{name}': Config must subclass behaviours.leaf.LeafConfig")
        if config.model_config.get("extra") != "forbid":
            raise RegistryError(f"leaf '{name}': Config must forbid extra keys")
        if "name" in config.model_fields:
            raise RegistryError(f"leaf '{name}': 'name' is reserved for the node name")
        known = self._specs.get(name)
        if known is not None and known.cls is not cls:
            raise RegistryError(
                f"leaf '{name}' from {origin or cls.__module__} clashes with {known.origin}"
            )
        self._specs[name] = LeafSpec(name, cls, origin or cls.__module__)

    def get(self, name: str) -> LeafSpec | None:
        return self._specs.get(name)

    def names(self) -> list[str]:
        return sorted(self._specs)

    def __iter__(self) -> Iterator[LeafSpec]:
        return iter(sorted(self._specs.values(), key=lambda s: s.name))

    def __contains__(self, name: object) -> bool:
        return name in self._specs


# Filled by `@leaf` at import time of the leaf modules; `load_registry` copies it.
_DECLARED: dict[str, type[Leaf]] = {}

L = TypeVar("L", bound=type[Leaf])


def leaf(name: str) -> Callable[[L], L]:
    """Class decorator: make `cls` available in trees as `name`."""

    def register(cls: L) -> L:
        Registry().add(name, cls)  # validates eagerly, so a bad leaf fails at import
        known = _DECLARED.get(name)
        if known is not None and known is not cls:
            raise RegistryError(f"leaf '{name}' declared twice: {known} and {cls}")
        _DECLARED[name] = cls
        return cls

    return register


def load_registry(plugins: bool = True) -> Registry:
    """The registry of the project's leaves plus, with `plugins`, every installed plugin."""
    for module in PROJECT_MODULES:
        importlib.import_module(module)
    registry = Registry()
    for name, cls in _DECLARED.items():
        registry.add(name, cls)
    if plugins:
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            target = ep.load()
            if inspect.ismodule(target):  # its @leaf decorators ran on import
                for name, cls in _DECLARED.items():
                    if name not in registry:
                        registry.add(name, cls, origin=f"entry point {ep.value}")
            elif callable(target):
                target(registry)
            else:
                raise RegistryError(f"entry point {ep.value} is neither a module nor a callable")
    return registry
