"""JSON Schemas of tree files, task specs and variant files, generated from the node
registry (constructs and leaves) and the task-spec model.

Editors with a YAML language server use them to complete node types and params and to flag
unknown keys. Every param also accepts a `${...}` reference string, since references are
resolved at load time; `crux validate` remains the authority on the resolved values. A
variant's `task:` overlay is the task schema with nothing required (it is merged onto a
complete spec); its `substitute:` values are tree nodes.

A node is one object schema whose properties are the node types, exactly one of them set
(or the bare name of a leaf that needs no params): yaml-language-server then completes each
type once, under its own name. One definition per type made it list every type twice, as
`sequence` and as its definition's name `node.sequence`.

The project's schemas (its own leaves, no plugins) are committed in `schemas/`, where the
files' modelines point, so a fresh checkout completes and checks in the editor before anything
is installed; `crux schema --write` rewrites them and a test keeps them current.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from pydantic import BaseModel
from pydantic.json_schema import models_json_schema

from behaviours.ports import Port
from behaviours.registry import Children, Construct, Registry
from crux.cell_file import cell_schema
from crux.task import TaskFile
from crux.variants import VARIANT_KEYS

SCHEMA_ID = "https://crux.invalid/schemas/tree.json"  # a name, never fetched
TASK_ID = "https://crux.invalid/schemas/task.json"
VARIANT_ID = "https://crux.invalid/schemas/variant.json"
KINDS = ("tree", "task", "variant", "cell")
REFERENCE = {"type": "string", "pattern": r"^.*\$\{(task|params)\.[^}]+\}.*$"}
NODE = {"$ref": "#/$defs/node"}
SCHEMA_DIR = Path("schemas")  # in the repository; the modelines point here


def shipped_schemas(registry: Registry) -> dict[Path, str]:
    """The committed schema files (`SCHEMA_DIR`), as `crux schema --write` writes them."""
    return {
        SCHEMA_DIR / f"{kind}.schema.json": json.dumps(schema_of(kind, registry), indent=2) + "\n"
        for kind in KINDS
    }


def tree_schema(registry: Registry) -> dict[str, Any]:
    """The schema of one tree file."""
    models: dict[str, type[BaseModel]] = {}
    summaries = {}
    for spec in registry:
        models[spec.name] = spec.config
        summaries[spec.name] = spec.summary
    refs, generated = models_json_schema(
        [(m, "validation") for m in dict.fromkeys(models.values())],
        ref_template="#/$defs/{model}",
    )
    defs: dict[str, Any] = generated.get("$defs", {})
    for definition in defs.values():
        for name, prop in definition.get("properties", {}).items():
            definition["properties"][name] = {"anyOf": [prop, REFERENCE]}
    bodies: dict[str, Any] = {}
    bare = []
    for name, model in models.items():
        construct = registry.construct(name)
        leaf = registry.leaf(name)
        ports = leaf.cls.ports if leaf is not None else ()
        body = _node_body(construct, refs[(model, "validation")]["$ref"], defs, ports)
        bodies[name] = {"description": summaries[name], **body}
        if construct is None and not _required(defs, model):
            bare.append(name)
    node_types = {
        "type": "object",
        "description": "a node: one key, its type",
        "properties": bodies,
        "additionalProperties": False,
    }
    # The one-key rule apart: beside the properties, yaml-language-server counts the key
    # being typed and completes nothing under an empty `root:`.
    one_key = {"minProperties": 1, "maxProperties": 1}
    defs["node"] = {
        "anyOf": [
            {"allOf": [node_types, one_key]},
            {"enum": bare, "description": "a leaf that needs no params, by its name alone"},
        ]
    }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": SCHEMA_ID,
        "title": "Crux behaviour tree",
        "type": "object",
        "required": ["root"],
        "additionalProperties": False,
        "properties": {
            "tree": {"type": "string", "minLength": 1},
            "description": {"type": "string"},
            "params": {
                "type": "object",
                "additionalProperties": {
                    "anyOf": [
                        {"type": "null"},
                        {
                            "type": "object",
                            "properties": {"default": {}, "description": {"type": "string"}},
                            "additionalProperties": False,
                        },
                    ]
                },
            },
            "root": NODE,
        },
        "$defs": defs,
    }


def _required(defs: dict[str, Any], model: type[BaseModel]) -> bool:
    return bool(defs.get(model.__name__, {}).get("required"))


def _node_body(
    construct: Construct | None, ref: str, defs: dict[str, Any], ports: tuple[Port, ...] = ()
) -> dict[str, Any]:
    """The value under a node's type key: its params plus name and, for a construct, its
    slots (`construct` is None for a leaf), for a leaf with `ports` their remapping."""
    params = defs[ref.rsplit("/", 1)[1]]
    properties = dict(params.get("properties", {}))
    properties["name"] = {"type": "string", "minLength": 1, "pattern": "^[^/]+$"}
    if any(p.remappable for p in ports):
        properties["ports"] = _ports_schema(ports)
    required = list(params.get("required", []))
    for slot in construct.slots if construct is not None else ():
        properties[slot.key] = _slot_schema(slot) if isinstance(slot, Children) else NODE
        required.append(slot.key)
    body: dict[str, Any] = {
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": False,
    }
    list_slot = construct.list_slot if construct is not None else None
    if list_slot is not None:
        return {"anyOf": [body, _slot_schema(list_slot)]}
    if not required:
        return {"anyOf": [body, {"type": "null"}]}
    return body


def _ports_schema(ports: tuple[Port, ...]) -> dict[str, Any]:
    """A leaf's `ports:` remapping: its remappable ports, each to a key in braces."""
    key = {"type": "string", "pattern": r"^\{.+\}$", "description": 'a blackboard key, "{key}"'}
    return {
        "type": "object",
        "description": "remap ports to other blackboard keys (docs/trees.md, Dataflow)",
        "properties": {
            p.name: {"anyOf": [{**key, "description": f"{p.direction} {p.key}"}, REFERENCE]}
            for p in ports
            if p.remappable
        },
        "additionalProperties": False,
    }


def _slot_schema(slot: Children) -> dict[str, Any]:
    schema: dict[str, Any] = {"type": "array", "items": NODE, "minItems": slot.least}
    if slot.most is not None:
        schema["maxItems"] = slot.most
    return schema


def task_schema() -> dict[str, Any]:
    """The schema of a task spec (`tasks/<task>/task.yaml`)."""
    schema = TaskFile.model_json_schema(ref_template="#/$defs/{model}")
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": TASK_ID,
        **schema,
        "title": "Crux task spec",
    }


def variant_schema(registry: Registry) -> dict[str, Any]:
    """The schema of a variant file: a partial task spec and substitution rules."""
    task = TaskFile.model_json_schema(ref_template="#/$defs/task.{model}")
    defs = {f"task.{k}": _optional(v) for k, v in task.pop("$defs", {}).items()}
    defs["task"] = _optional(task)
    defs.update(tree_schema(registry)["$defs"])
    properties: dict[str, Any] = {
        "variant": {"type": "string", "minLength": 1},
        "description": {"type": "string"},
        "task": {"$ref": "#/$defs/task"},
        "substitute": {
            "type": "object",
            "description": "node path pattern (* within a segment, ** any segments) -> node",
            "propertyNames": {"pattern": r"^(\*\*|[A-Za-z0-9_.*-]+)(/(\*\*|[A-Za-z0-9_.*-]+))*$"},
            "additionalProperties": NODE,
        },
    }
    assert tuple(properties) == VARIANT_KEYS
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": VARIANT_ID,
        "title": "Crux product variant",
        "type": "object",
        "additionalProperties": False,
        "properties": properties,
        "$defs": defs,
    }


def _optional(schema: dict[str, Any]) -> dict[str, Any]:
    """`schema` with no property required, at any depth (an overlay states only changes)."""
    out = {k: v for k, v in schema.items() if k != "required"}
    for key in ("properties", "$defs"):
        if key in out:
            out[key] = {k: _optional(v) for k, v in out[key].items()}
    return out


def schema_of(kind: str, registry: Registry) -> dict[str, Any]:
    """The schema of one file kind (one of `KINDS`)."""
    if kind == "task":
        return task_schema()
    if kind == "variant":
        return variant_schema(registry)
    if kind == "cell":
        return cell_schema()
    return tree_schema(registry)
