"""Node params: references resolved, validated with the node's pydantic model, and every
problem reported where its text was written.

A param value that is exactly `${params.X}` is reported where X's value was written (the
includer's `params:` entry or X's default), since that is the text to fix; the message
names the node and line that use it. Params typed with a `behaviours.leaf.TaskName` marker
(objects, cameras) are checked against the task spec when one is given. One value passed
to several nodes is one problem.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any, TypeVar, get_args

import yaml
from pydantic import BaseModel, ValidationError

from behaviours.leaf import TaskName
from crux.compiler.build import Build, Entry, Site
from crux.problems import did_you_mean, echo
from crux.references import UNRESOLVED, resolve
from crux.yaml_source import STR, inside, to_python, walk
from skills.task_spec import TaskSpec

PARAM_REF = re.compile(r"^\$\{\s*params\.([A-Za-z_][A-Za-z0-9_]*)\s*\}$")
M = TypeVar("M", bound=BaseModel)


def value(b: Build, node: yaml.Node, at: Site) -> tuple[Any, bool]:
    """(python value, ok) of a node with references resolved in `at.scope`."""
    ok = True

    def on_string(s: yaml.ScalarNode) -> Any:
        nonlocal ok
        v = resolve(s, at.scope, at.file, b.problems, at.path)
        if v is UNRESOLVED:
            ok = False
        return v

    result = to_python(node, on_string)
    return (result if ok else UNRESOLVED), ok


def config(
    b: Build,
    model: type[M],
    fields: dict[str, Entry],
    at: Site,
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
                b.problems.at(at.file, mark_of(knode), f"{text}: it is now {moved}", at.path)
            else:
                hint = did_you_mean(key, [*known, *structural, "name"])
                b.problems.at(at.file, mark_of(knode), text, at.path, hint)
            failed.add(key)
            continue
        result, ok = value(b, vnode, at)
        if ok:
            data[key] = result
        else:
            failed.add(key)
    misnamed = check_names(b, model, fields, data, at, typ)
    try:
        validated = model.model_validate(data)
    except ValidationError as err:
        report(b, err, fields, failed, at, owner, typ, model, misnamed)
        return None
    return None if failed else validated


def report(
    b: Build,
    err: ValidationError,
    fields: dict[str, Entry],
    failed: set[str],
    at: Site,
    owner: yaml.Node,
    typ: str,
    model: type[BaseModel],
    misnamed: bool = False,
) -> None:
    """Pydantic errors at their own lines; with `misnamed` (a param names nothing in the
    task), the node's cross-field errors are left out: they compare that wrong name."""
    file, path = at.file, at.path
    merged: dict[tuple[str, int, int], tuple[str, yaml.Mark, list[str]]] = {}
    for e in err.errors(include_url=False):
        loc = e["loc"]
        if (loc and loc[0] in failed) or (misnamed and not loc):
            continue
        if e["type"] == "missing" and len(loc) == 1:
            field = model.model_fields[str(loc[0])]
            hint = field.description or ""
            b.problems.at(file, owner.start_mark, f"'{typ}' needs param '{loc[0]}'", path, hint)
            continue
        mark, where = _locate(fields, loc, owner, e["type"] == "extra_forbidden")
        quiet = not loc or e["type"] in ("missing", "extra_forbidden")
        text = e["msg"] if quiet else f"{e['msg']}, got {echo(e['input'])}"
        subject = f"param '{where}'" if where else f"'{typ}'"
        written, note = file, ""
        entry = fields.get(str(loc[0])) if loc else None
        if entry is not None and e["type"] != "extra_forbidden":
            written, mark, note = origin(b, entry[1], file)
            offset = (e.get("ctx") or {}).get("offset")  # an error inside a condition's text
            if isinstance(offset, int) and not note and isinstance(entry[1], yaml.ScalarNode):
                mark = inside(entry[1], offset)
        if note:
            subject = f"'{typ}' {subject} (given {note})"
        key = (written, mark.line, mark.column)
        merged.setdefault(key, (written, mark, [subject]))[2].append(text)
    for written, mark, (subject, *texts) in merged.values():
        reason = "; or ".join(dict.fromkeys(texts))
        seen = (written, mark.line, mark.column, reason)
        if seen in b.named:  # one value passed to several leaves: one problem
            continue
        b.named.add(seen)
        b.problems.at(written, mark, f"{subject}: {reason}", path)


def origin(b: Build, node: yaml.Node, file: str) -> tuple[str, yaml.Mark, str]:
    """(file, mark, note) of where a param value was written: for a value that is exactly
    `${params.X}`, where X got its value (note: how it is used here), else `node` itself."""
    name = _param_ref(node)
    if name is not None and b.origins and name in b.origins[-1]:
        written, mark = b.origins[-1][name]
        used = node.start_mark
        return written, mark, f"as ${{params.{name}}} at {file}:{used.line + 1}:{used.column + 1}"
    return file, node.start_mark, ""


def check_names(
    b: Build,
    model: type[BaseModel],
    fields: dict[str, Entry],
    data: dict[str, Any],
    at: Site,
    typ: str,
) -> bool:
    """Params marked `TaskName` must name an entry of the task spec (when one is given);
    True when one does not."""
    misnamed = False
    if b.task is None:
        return misnamed
    for key, field in model.model_fields.items():
        marker = _task_name(field.metadata, field.annotation)
        given = data.get(key)
        if marker is None or not isinstance(given, str) or key not in fields:
            continue
        names = _defined(b.task, marker.section)
        if names is None or given in names:
            continue
        misnamed = True
        written, mark, note = origin(b, fields[key][1], at.file)
        seen = (written, mark.line, mark.column, given)
        if seen in b.named:  # one name passed to several leaves: one problem
            continue
        b.named.add(seen)
        where = f"task spec {b.task_file}".rstrip()
        subject = f"'{typ}' param '{key}'" + (f" (given {note})" if note else "")
        b.problems.at(
            written,
            mark,
            f"{subject}: no {marker.what} {echo(given)} in {where}",
            at.path,
            did_you_mean(given, names),
        )
    return misnamed


def mark_of(node: yaml.Node | None) -> yaml.Mark | None:
    return node.start_mark if node is not None else None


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
