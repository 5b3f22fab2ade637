"""`crux leaves [NAME...]`: every node type a tree can use, from the registry.

What a new user needs before writing a tree: each construct (with its child slots) and each
leaf (with the module or plugin it comes from), its one line of help, and each param's type,
default (or `required`) and description. It reads the same registry as the compiler and the
schema, plugins included, so it cannot drift from what `crux validate` accepts.
"""

from __future__ import annotations

import re
import types
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import typer
from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from behaviours.registry import Children, Construct, LeafSpec, load_registry
from crux.problems import did_you_mean

EXIT_INVALID = 2


def leaves(
    names: Annotated[
        list[str] | None, typer.Argument(help="node types to show (default: all)")
    ] = None,
) -> None:
    """List every construct and leaf with one line of help and its params (type, default,
    description); docs/trees.md has the constructs, docs/skills.md the robot leaves."""
    registry = load_registry()
    specs = list(registry)
    if names:
        unknown = [n for n in names if n not in registry]
        if unknown:
            hints = [did_you_mean(n, (s.name for s in specs)) for n in unknown]
            said = ", ".join(f"{n} ({h})" if h else n for n, h in zip(unknown, hints, strict=True))
            typer.echo(f"unknown node type(s): {said}; crux leaves lists them all", err=True)
            raise typer.Exit(EXIT_INVALID)
        specs = [s for s in specs if s.name in names]
    typer.echo("\n\n".join(describe(spec) for spec in specs))


def describe(spec: Construct | LeafSpec) -> str:
    """One node type: its heading, help line and one line per param."""
    if isinstance(spec, Construct):
        slots = ", ".join(_slot(s) for s in spec.slots)
        head = f"{spec.name}  (construct{'; ' + slots if slots else ''})"
    else:
        head = f"{spec.name}  (leaf, {spec.origin})"
    lines = [head, f"  {spec.summary}" if spec.summary else "  (no help line)"]
    params = _params(spec.config)
    lines += params if params else ["  no params"]
    return "\n".join(lines)


def _slot(slot: object) -> str:
    if isinstance(slot, Children):
        most = "" if slot.most is None else f"-{slot.most}"
        count = f"{slot.least}{most}" if slot.most != slot.least else str(slot.least)
        return f"{slot.key}: {count}{'+' if slot.most is None else ''} nodes"
    key = getattr(slot, "key", "child")
    return f"{key}: {'a leaf' if getattr(slot, 'leaf', False) else 'one node'}"


def _params(model: type[BaseModel]) -> list[str]:
    out = []
    for name, field in model.model_fields.items():
        if field.is_required():
            default = "required"
        elif field.default_factory is not None:
            default = "default: computed"
        else:
            default = f"default {_value(field.default)}"
        text = (field.description or "").split("\n")[0]
        out.append(
            f"  - {name}: {_type(field.annotation)}, {default}" + (f"; {text}" if text else "")
        )
    return out


def _value(value: Any) -> str:
    """As YAML writes it: null, true, 0.5, 'text'."""
    if value is None or value is PydanticUndefined:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def _type(annotation: Any) -> str:
    """A param's type as a tree author reads it: `float | null`, `list[str]`, `CriticalSegment`."""
    origin = get_origin(annotation)
    args = get_args(annotation)
    if origin is Annotated:
        return _type(args[0])
    if origin in (Union, types.UnionType):
        return " | ".join(_type(a) for a in args)
    if origin is Literal:
        return " | ".join(repr(a) for a in args)
    if annotation is type(None):
        return "null"
    if origin is not None:
        inner = ", ".join("..." if a is Ellipsis else _type(a) for a in args)
        return f"{getattr(origin, '__name__', str(origin))}[{inner}]"
    name = getattr(annotation, "__name__", None)
    return name if name else re.sub(r"\b[\w.]+\.", "", str(annotation))
