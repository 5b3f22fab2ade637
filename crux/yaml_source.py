"""Safe YAML reading that keeps line/column marks and never constructs objects.

Files are only *composed* (PyYAML's node graph with start marks), never loaded: every node
tag is checked against the plain YAML types and anything else (`!!python/object`, custom
`!tags`, `!!binary`, merge keys) is reported as a problem, so no tag can run code. Values are
then built from the nodes by `to_python`, which knows where each came from.

Scalars with a core tag are built once while checking: text that is not what its tag says
(`!!int "three"`, `!!bool maybe`, a plain `0x_` that reads as an int) is a problem at its
mark, and the node is kept as a string so the rest of the file is still checked. Keys
longer than `MAX_NAME` characters are problems too (names are echoed in messages and paths).

`locate` is the one way from a pydantic error's location to the file:line:col that wrote it
(trees, task specs, variants and sweep specs all report through it); `deep_merge` the one
way an overlay (a variant, a trial's overrides) is merged onto a mapping.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import yaml
from yaml.constructor import SafeConstructor

from crux.problems import Problems, echo

Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when present: 10x faster

TAG = "tag:yaml.org,2002:"
MAP, SEQ, STR = TAG + "map", TAG + "seq", TAG + "str"
_SCALARS = {TAG + "null", TAG + "bool", TAG + "int", TAG + "float", STR, TAG + "timestamp"}
MAX_BYTES = 1 << 20  # 1 MiB: a tree or spec is a few kB; more is a mistake (or an attack)
MAX_NODES = 100_000  # nodes after aliases are expanded: stops "billion laughs" alias bombs
MAX_NAME = 100  # characters of a key or a name: the longest shipped one has 22
_constructor = SafeConstructor()
_BUILD: dict[str, Callable[[yaml.ScalarNode], Any]] = {
    TAG + "null": _constructor.construct_yaml_null,
    TAG + "bool": _constructor.construct_yaml_bool,
    TAG + "int": _constructor.construct_yaml_int,
    TAG + "float": _constructor.construct_yaml_float,
}
_WHAT = {TAG + "int": "an integer", TAG + "float": "a number", TAG + "bool": "a boolean"}


def compose_file(path: Path, shown: str, problems: Problems) -> yaml.Node | None:
    """Compose `path` into a checked node graph; None (with problems) when unusable.

    `shown` is the file name used in messages (as the user typed it).
    """
    try:
        data = path.read_bytes()
    except OSError as err:
        problems.at(shown, None, f"cannot read file: {err.strerror or err}")
        return None
    if len(data) > MAX_BYTES:
        problems.at(shown, None, f"file is too large: {len(data)} bytes (the limit is 1 MiB)")
        return None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start)
        col = err.start - (data.rfind(b"\n", 0, err.start) + 1)
        mark = yaml.Mark(shown, err.start, line, col, None, None)
        problems.at(shown, mark, f"not UTF-8 text: byte 0x{data[err.start]:02x} ({err.reason})")
        return None
    return compose_text(text, shown, problems)


def compose_text(text: str, shown: str, problems: Problems, what: str = "file") -> yaml.Node | None:
    """Compose YAML `text`; syntax errors and forbidden tags become problems.

    A graph with forbidden tags is still returned (tags are inert in a node graph), so the
    rest of the file is checked in the same pass. `what` names the text in messages.
    """
    try:
        node = yaml.compose(text, Loader=Loader)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        message = f"YAML syntax error: {err.problem or err.context}"
        if err.context and err.context_mark is not None and err.problem_mark is not None:
            opened = err.context_mark
            what = err.context.removeprefix("while parsing ")
            message += f" ({what} opened at {opened.line + 1}:{opened.column + 1})"
        problems.at(shown, mark, message)
        return None
    except yaml.YAMLError as err:
        problems.at(shown, None, f"YAML error: {err}")
        return None
    if node is None:
        problems.at(shown, None, f"{what} is empty")
        return None
    # Problems are recorded and compilation goes on to find more; only a graph with
    # non-string keys (every consumer indexes mappings by string) or one too big to expand
    # is unusable.
    if not _check(node, shown, problems):
        return None
    return node if _expands_small(node, shown, problems) else None


def _expands_small(root: yaml.Node, shown: str, problems: Problems) -> bool:
    """False (with a problem) when aliases are recursive or expand past `MAX_NODES` nodes.

    Sizes are memoised per shared node, so the check is linear in the composed graph even
    when the expansion is exponential.
    """
    size: dict[int, int] = {}
    active: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        children = _children(node)
        if done:
            active.discard(id(node))
            size[id(node)] = 1 + sum(size[id(c)] for c in children)
            if size[id(node)] > MAX_NODES:
                problems.at(
                    shown,
                    node.start_mark,
                    f"aliases expand to more than {MAX_NODES} nodes: not a tree",
                )
                return False
            continue
        if id(node) in size:
            continue
        if id(node) in active:
            problems.at(shown, node.start_mark, "recursive alias: a node contains itself")
            return False
        active.add(id(node))
        stack.append((node, True))
        for child in children:
            if id(child) in active:
                problems.at(shown, child.start_mark, "recursive alias: a node contains itself")
                return False
            if id(child) not in size:
                stack.append((child, False))
    return True


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _check(root: yaml.Node, shown: str, problems: Problems) -> bool:
    """Reject non-plain tags, non-string keys and duplicate keys anywhere in the graph;
    False when a mapping has a non-string key."""
    usable = True
    seen: set[int] = set()
    stack = [root]
    while stack:
        node = stack.pop()
        if id(node) in seen:  # anchors/aliases share nodes
            continue
        seen.add(id(node))
        if isinstance(node, yaml.ScalarNode):
            if node.tag not in _SCALARS:
                problems.at(shown, node.start_mark, _tag_message(node.tag))
            elif not _builds(node):
                tag = node.tag.replace(TAG, "!!")
                problems.at(
                    shown,
                    node.start_mark,
                    f"{tag} {echo(node.value)} is not {_WHAT[node.tag]}",
                    hint="fix the value, or quote it to make it a string",
                )
                node.tag = STR  # checked on as the text it is
        elif isinstance(node, yaml.SequenceNode):
            if node.tag != SEQ:
                problems.at(shown, node.start_mark, _tag_message(node.tag))
            stack.extend(node.value)
        elif isinstance(node, yaml.MappingNode):
            if node.tag != MAP:
                problems.at(shown, node.start_mark, _tag_message(node.tag))
            keys: dict[str, yaml.Node] = {}
            for key, value in node.value:
                if not (isinstance(key, yaml.ScalarNode) and key.tag == STR):
                    what = "merge keys (<<)" if key.tag == TAG + "merge" else "non-string keys"
                    problems.at(shown, key.start_mark, f"{what} are not allowed in trees")
                    usable = False
                elif key.value in keys:
                    first = keys[key.value].start_mark.line + 1
                    problems.at(
                        shown,
                        key.start_mark,
                        f"duplicate key {echo(key.value)} (first on line {first})",
                    )
                else:
                    keys[key.value] = key
                    if (too_long := long_name(key.value)) is not None:
                        problems.at(shown, key.start_mark, too_long)
                stack.append(value)
    return usable


def _builds(node: yaml.ScalarNode) -> bool:
    """Whether a core-tagged scalar's text is what its tag says."""
    build = _BUILD.get(node.tag)
    try:
        if build is not None:
            build(node)
    except (ValueError, LookupError):  # int(''), a bool not in the table, ''[0]
        return False
    return True


def long_name(text: str) -> str | None:
    """The problem with a key or name longer than `MAX_NAME` characters (None: not too long)."""
    if len(text) <= MAX_NAME:
        return None
    return f"{echo(text)} is too long: names and keys are at most {MAX_NAME} characters"


def _tag_message(tag: str) -> str:
    tag = tag.replace(TAG, "!!")
    return (
        f"tag {echo(tag)} is not allowed: trees hold plain YAML data only, nothing is constructed"
    )


def scalar(node: yaml.ScalarNode) -> Any:
    """The Python value of a checked scalar node (timestamps stay strings)."""
    build = _BUILD.get(node.tag)
    return build(node) if build is not None else node.value


def parse_value(name: str, text: str, problems: Problems) -> Any:
    """The value of `--param NAME=TEXT`: TEXT read as YAML exactly like a file (composed,
    tags and scalars checked, nothing constructed); problems are located at
    `--param NAME:LINE:COL` and quote the text."""
    found = Problems()
    node = compose_text(text, f"--param {name}", found, "the value")
    for problem in found:
        message = f"{problem.message} (in --param {name}={echo(text)})"
        problems.append(replace(problem, message=message))
    if node is None or found:
        return None
    return to_python(node, lambda s: s.value)


def items(node: yaml.MappingNode) -> Iterator[tuple[str, yaml.Node, yaml.Node]]:
    """(key, key node, value node) of a checked mapping."""
    for key, value in node.value:
        yield key.value, key, value


def to_python(node: yaml.Node, on_string: Callable[[yaml.ScalarNode], Any]) -> Any:
    """Plain Python data from a checked node; `on_string` builds string scalars (references)."""
    if isinstance(node, yaml.ScalarNode):
        return on_string(node) if node.tag == STR else scalar(node)
    if isinstance(node, yaml.SequenceNode):
        return [to_python(n, on_string) for n in node.value]
    return {k.value: to_python(v, on_string) for k, v in node.value}


def kind(node: yaml.Node) -> str:
    """What a node is, in words, for messages."""
    if isinstance(node, yaml.MappingNode):
        return "a mapping"
    if isinstance(node, yaml.SequenceNode):
        return "a list"
    if node.tag == TAG + "null":
        return "nothing (null)"
    return f"the scalar {echo(node.value)}"


Step = tuple[yaml.Node | None, yaml.Node]  # (key node, value node); no key for a list item
Location = tuple[str | int, ...]  # keys and list indexes, as in a pydantic error's `loc`


def child(node: yaml.Node, part: str | int) -> Step | None:
    """(key node, value node) of a mapping key or list index; None when absent. A key written
    twice (a problem already) is its last copy: the one the data holds."""
    if isinstance(node, yaml.MappingNode):
        found = None
        for key, value in node.value:
            if key.value == part:
                found = (key, value)
        return found
    if isinstance(node, yaml.SequenceNode) and isinstance(part, int) and part < len(node.value):
        return None, node.value[part]
    return None


def walk(node: yaml.Node, loc: Location) -> list[Step]:
    """The steps along `loc` from `node`, as far as the file has them (a value that came from
    elsewhere, a union member's tag in `loc`, stop the walk)."""
    steps: list[Step] = []
    for part in loc:
        found = child(node, part)
        if found is None:
            break
        steps.append(found)
        node = found[1]
    return steps


def find(node: yaml.Node, loc: Location) -> yaml.Node | None:
    """The value node at `loc` below `node`; None unless the file has all of `loc`."""
    steps = walk(node, loc)
    return steps[-1][1] if steps and len(steps) == len(loc) else None


def locate(root: yaml.Node, loc: Location, key: bool = False) -> yaml.Mark:
    """The mark of the deepest node the file has on `loc` (`root` when none); with `key`, of
    that step's key node when it has one (where an unknown key is reported)."""
    steps = walk(root, loc)
    if not steps:
        return root.start_mark
    knode, vnode = steps[-1]
    return (knode if key and knode is not None else vnode).start_mark


def inside(node: yaml.ScalarNode, offset: int) -> yaml.Mark:
    """The mark of character `offset` of a scalar's value (where an expression's error is),
    when the file holds the value as written on one line: plain, or quoted without escapes
    (the lengths agree); otherwise the scalar's own mark."""
    start, end, text = node.start_mark, node.end_mark, node.value
    quote = {None: 0, "": 0, "'": 1, '"': 1}.get(node.style)
    if (
        quote is None
        or start.line != end.line
        or not text.isascii()  # the C loader's marks may count bytes
        or end.index - start.index != len(text) + 2 * quote
        or not 0 <= offset <= len(text)
    ):
        return start
    shift = quote + offset
    return yaml.Mark(start.name, start.index + shift, start.line, start.column + shift, None, None)


def deep_merge(base: dict[str, Any], overlay: dict[str, Any]) -> dict[str, Any]:
    """`base` with `overlay` merged in, mappings recursively, lists replaced (inputs untouched)."""
    out = copy.deepcopy(base)
    for key, value in overlay.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out
