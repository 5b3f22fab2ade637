"""Text rendering of a compiled tree: one line per node with its type, params and the
blackboard keys it reads and writes; the dataflow edges for the Graphviz drawing.

py_trees' own ascii tree shows names only; an engineer reading a tree with named nodes also
wants to see what each node is (`detect  retry  attempts=3`), how it was configured and
what it passes to the others (`reads /objects/hole/pose`).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

import pydot
from py_trees import composites, decorators
from py_trees.behaviour import Behaviour

from crux.compiler import CompiledTree, NodeInfo


def text_tree(tree: CompiledTree) -> str:
    return "\n".join(_lines(tree, tree.root, "", "")) + "\n"


def _lines(tree: CompiledTree, node: Behaviour, lead: str, indent: str) -> Iterator[str]:
    info = tree.info(node)
    label = f"{node.name}  {info.type}" if info.type != node.name else node.name
    label += "".join(f"  {k}={v!r}" for k, v in info.params.items())
    yield f"{lead}{label}{ports_text(info)}"
    for i, child in enumerate(node.children):
        last = i == len(node.children) - 1
        yield from _lines(
            tree,
            child,
            indent + ("└── " if last else "├── "),
            indent + ("    " if last else "│   "),
        )


def ports_text(info: NodeInfo) -> str:
    """`  reads K, ...  writes K, ...` (a remapped key with its port: `K (pose)`)."""
    parts = []
    for direction, verb in (("input", "reads"), ("output", "writes")):
        keys = [
            b.key + (f" ({b.port.name})" if b.remapped else "")
            for b in info.ports
            if b.port.direction == direction
        ]
        if keys:
            parts.append(f"  {verb} {', '.join(keys)}")
    return "".join(parts)


# How each kind of node is drawn (py_trees' shapes and colours) and what the legend says.
_STYLES: dict[str, tuple[str, str, str]] = {
    "sequence": ("box", "orange", "sequence: children in order until one fails"),
    "fallback": ("octagon", "cyan", "fallback: children in order until one succeeds"),
    "parallel": ("parallelogram", "gold", "parallel: children side by side"),
    "control": ("hexagon", "lightskyblue", "control node (if_then_else, switch, try_catch ...)"),
    "decorator": ("ellipse", "ghostwhite", "decorator (retry, timeout, subtree ...)"),
    "leaf": ("box", "lightgray", "leaf (a skill, a check, a blackboard write ...)"),
}
_MEMORY = (
    "keeps its place between ticks: resumes at the RUNNING child "
    "(a parallel: does not re-run finished ones)"
)
_KEY = "blackboard key: writer -> key -> reader (dashed: an input the reader does without)"
MAX_PARAMS = 5  # param lines on a node; the rest are counted
MAX_PARAM_TEXT = 40  # characters of one param line


def _kind(node: Behaviour) -> str:
    if isinstance(node, composites.Selector):
        return "fallback"
    if isinstance(node, composites.Sequence):
        return "sequence"
    if isinstance(node, composites.Parallel):
        return "parallel"
    if isinstance(node, composites.Composite):
        return "control"
    if isinstance(node, decorators.Decorator):
        return "decorator"
    return "leaf"


def _keeps_place(node: Behaviour) -> bool:
    """py_trees' memory (sequence, fallback) or synchronised policy (parallel), which its own
    drawing marks with glyphs that most fonts lack."""
    if isinstance(node, composites.Parallel):
        return bool(node.policy.synchronise)
    return bool(getattr(node, "memory", False))


def _short(value: Any) -> str:
    """A param value in a few characters: a mapping by its keys, a list by its length."""
    if isinstance(value, Mapping):
        return "{" + ", ".join(str(k) for k in value) + "}"
    if isinstance(value, list | tuple) and len(value) > 3:
        return f"[{len(value)} values]"
    return repr(value)


def _html(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _label(node: Behaviour, info: NodeInfo) -> str:
    """Graphviz HTML label: the name in bold, the type in italics (both at once for a node
    its type names), then the params the tree sets, one a line."""
    if info.type == node.name:
        lines = [f"<b><i>{_html(node.name)}</i></b>"]
    else:
        lines = [f"<b>{_html(node.name)}</b>", f"<i>{_html(info.type)}</i>"]
    params = [f"{k}={_short(v)}" for k, v in info.params.items()]
    if len(params) > MAX_PARAMS:
        params[MAX_PARAMS - 1 :] = [f"+{len(params) - MAX_PARAMS + 1} more params"]
    for line in params:
        cut = line if len(line) <= MAX_PARAM_TEXT else line[: MAX_PARAM_TEXT - 3] + "..."
        lines.append(f'<font point-size="8">{_html(cut)}</font>')
    return "<" + "<br/>".join(lines) + ">"


def dot_graph(tree: CompiledTree) -> pydot.Dot:
    """The tree as a Graphviz graph: each node with its name, type and set params, shaped by
    its kind, a double border where it keeps its place; its blackboard keys and their
    edges; a legend of what the drawing uses."""
    graph = pydot.Dot("tree", graph_type="digraph", ordering="out")
    font = {"fontname": "Helvetica", "fontsize": "10"}
    graph.set_node_defaults(style="filled", **font)
    graph.set_edge_defaults(fontcolor="blue", **font)
    ids: dict[Any, str] = {}
    used: list[str] = []

    def add(node: Behaviour) -> None:
        ids[node.id] = f"n{len(ids)}"
        kind = _kind(node)
        used.append(kind)
        shape, colour, _ = _STYLES[kind]
        drawn = pydot.Node(
            ids[node.id], label=_label(node, tree.info(node)), shape=shape, fillcolor=colour
        )
        if _keeps_place(node):
            drawn.set("peripheries", "2")
            used.append("memory")
        graph.add_node(drawn)
        for child in node.children:
            add(child)
            # heavy: the tree's edges stay short and straight, the children in order
            graph.add_edge(pydot.Edge(ids[node.id], ids[child.id], weight="10"))

    add(tree.root)
    if _add_dataflow(graph, tree, ids):
        used.append("key")
    _add_legend(graph, used)
    return graph


def _add_dataflow(graph: pydot.Dot, tree: CompiledTree, ids: dict[Any, str]) -> bool:
    """Draw each blackboard key as a box, an edge from every node that writes it and to
    every node that reads it (dashed: an input the node does without); False if none."""
    keys: set[str] = set()
    for node in tree.root.iterate():
        for b in tree.info(node).ports:
            box = f"key {b.key}"
            if b.key not in keys:
                keys.add(b.key)
                label = b.key.replace("\\", "\\\\")  # Graphviz reads \N, \G ... as escapes
                graph.add_node(
                    pydot.Node(box, label=label, shape="note", color="blue", fillcolor="white")
                )
            if b.port.direction == "output":
                graph.add_edge(pydot.Edge(ids[node.id], box, color="blue", label=b.port.name))
            else:
                style = "solid" if b.port.required else "dashed"
                edge = pydot.Edge(  # the reader stays at its depth in the tree
                    box, ids[node.id], color="blue", style=style, label=b.port.name,
                    constraint="false",
                )  # fmt: skip
                graph.add_edge(edge)
    return bool(keys)


def _add_legend(graph: pydot.Dot, used: list[str]) -> None:
    """A table of each kind of node, border and box the drawing holds: one node, so the
    tree's layout keeps its children's order."""
    rows = [
        '<tr><td><b>name</b><br/><i>type</i></td><td align="left">a node: its name, its '
        "type (bold italics: a node its type names), the params the tree sets</td></tr>"
    ]
    for entry in dict.fromkeys(used):
        if entry == "memory":
            sample, colour, text = "double border", "white", _MEMORY
        elif entry == "key":
            sample, colour, text = "note", "white", _KEY
        else:
            sample, colour, text = _STYLES[entry]
        rows.append(
            f'<tr><td bgcolor="{colour}">{sample}</td><td align="left">{_html(text)}</td></tr>'
        )
    table = '<table border="0" cellborder="1" cellspacing="0" cellpadding="3">'
    title = '<tr><td colspan="2"><b>legend</b></td></tr>'
    label = f"<{table}{title}{''.join(rows)}</table>>"
    graph.add_node(
        pydot.Node("legend", label=label, shape="plaintext", style="solid", fontsize="9")
    )
