"""`${task.a.b}` and `${params.x}` references, resolved at load time with located errors.

A scalar that is exactly one reference takes the referenced value with its type (a number,
a list, a mapping); references inside a longer string are interpolated as text. The task
spec and the subtree parameters are the only roots: a tree cannot reach anything else.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import yaml

from crux.problems import Problems, did_you_mean

REFERENCE = re.compile(r"\$\{([^}]*)\}")
ROOTS = ("task", "params")
NO_TASK_HINT = "pass --task TASK"  # the hint of a `${task...}` read with no task spec given


class Unresolved:
    """Marker for a value whose reference failed (the problem is already recorded)."""

    def __repr__(self) -> str:
        return "<unresolved>"


UNRESOLVED = Unresolved()


@dataclass
class Scope:
    """What references in one tree file can see."""

    task: Mapping[str, Any] | None
    params: dict[str, Any] = field(default_factory=dict)
    task_file: str = ""


def resolve(node: yaml.ScalarNode, scope: Scope, file: str, problems: Problems, path: str) -> Any:
    """The value of a string scalar with its references substituted, or UNRESOLVED."""
    text = node.value
    if "${" not in text:
        return text
    matches = list(REFERENCE.finditer(text))
    if not matches:
        problems.at(file, node.start_mark, "unterminated reference: '${' without '}'", path)
        return UNRESOLVED
    values = []
    for match in matches:
        value = _lookup(match.group(1).strip(), scope)
        if value is UNRESOLVED:  # a subtree param whose own reference failed: reported there
            return UNRESOLVED
        if isinstance(value, _Miss):
            problems.at(file, _mark(node, match.start()), value.message, path, value.hint)
            return UNRESOLVED
        values.append(value)
    if len(matches) == 1 and matches[0].span() == (0, len(text)):
        return values[0]
    pieces = iter(str(v) for v in values)
    return REFERENCE.sub(lambda _m: next(pieces), text)


@dataclass(frozen=True)
class _Miss:
    message: str
    hint: str = ""


def _lookup(expression: str, scope: Scope) -> Any:
    parts = expression.split(".")
    root, rest = parts[0], parts[1:]
    if root not in ROOTS or not rest or not all(rest):
        return _Miss(
            f"bad reference '${{{expression}}}': write ${{task.key.sub}} or ${{params.name}}",
            did_you_mean(root, ROOTS) if root not in ROOTS else "",
        )
    if root == "task":
        if scope.task is None:
            return _Miss(f"'${{{expression}}}' needs a task spec, but none was given", NO_TASK_HINT)
        value: Any = scope.task
        where = f"task spec {scope.task_file}".rstrip()
    else:
        value = scope.params
        where = "this tree's params"
    walked = [root]
    for part in rest:
        if isinstance(value, Mapping) and part in value:
            value = value[part]
        elif isinstance(value, list) and part.isdigit() and int(part) < len(value):
            value = value[int(part)]
        else:
            inside = ".".join(walked)
            if isinstance(value, Mapping):
                keys = [str(k) for k in value]
                return _Miss(f"{where} has no '{part}' in '{inside}'", did_you_mean(part, keys))
            return _Miss(f"'{inside}' in {where} is {type(value).__name__}, it has no '{part}'")
        walked.append(part)
    return value


def _mark(node: yaml.ScalarNode, offset: int) -> yaml.Mark:
    """The mark of character `offset` of a one-line scalar (start of the node otherwise)."""
    mark = node.start_mark
    if "\n" in node.value or node.style in ("|", ">"):
        return mark
    quote = 1 if node.style in ("'", '"') else 0
    return yaml.Mark(
        mark.name, mark.index + offset, mark.line, mark.column + offset + quote, None, None
    )
