"""JSON Schema of tree files, generated from the constructs and the leaf registry.

Editors with a YAML language server use it to complete node types and params and to flag
unknown keys. Every param also accepts a `${...}` reference string, since references are
resolved at load time; `crux validate` remains the authority on the resolved values.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel
from pydantic.json_schema import models_json_schema

from behaviours.registry import Registry
from crux.constructs import CONSTRUCTS

SCHEMA_ID = "https://crux.invalid/schemas/tree.json"  # a name, never fetched
REFERENCE = {"type": "string", "pattern": r"^.*\$\{(task|params)\.[^}]+\}.*$"}
NODE = {"$ref": "#/$defs/node"}


def tree_schema(registry: Registry) -> dict[str, Any]:
    """The schema of one tree file."""
    models: dict[str, type[BaseModel]] = {n: c.config for n, c in CONSTRUCTS.items()}
    summaries = {n: c.summary for n, c in CONSTRUCTS.items()}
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
    variants = []
    for name, model in models.items():
        body = _node_body(name, refs[(model, "validation")]["$ref"], defs)
        defs[f"node.{name}"] = {
            "type": "object",
            "description": summaries[name],
            "properties": {name: body},
            "required": [name],
            "additionalProperties": False,
        }
        variants.append({"$ref": f"#/$defs/node.{name}"})
        if CONSTRUCTS.get(name) is None and not _required(defs, model):
            variants.append({"const": name, "description": summaries[name]})
    defs["node"] = {"anyOf": variants}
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


def _node_body(name: str, ref: str, defs: dict[str, Any]) -> dict[str, Any]:
    """The value under a node's type key: its params plus name and structural keys."""
    params = defs[ref.rsplit("/", 1)[1]]
    properties = dict(params.get("properties", {}))
    properties["name"] = {"type": "string", "minLength": 1, "pattern": "^[^/]+$"}
    required = list(params.get("required", []))
    shape = CONSTRUCTS[name].shape if name in CONSTRUCTS else "leaf"
    if shape == "children":
        properties["children"] = {"type": "array", "items": NODE, "minItems": 1}
        required.append("children")
    elif shape == "child":
        properties["child"] = NODE
        required.append("child")
    elif shape == "guard":
        properties["condition"] = NODE
        properties["child"] = NODE
        required += ["condition", "child"]
    body: dict[str, Any] = {
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": False,
    }
    if shape == "children":
        return {"anyOf": [body, {"type": "array", "items": NODE, "minItems": 1}]}
    if not required:
        return {"anyOf": [body, {"type": "null"}]}
    return body
