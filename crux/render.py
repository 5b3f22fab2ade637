"""Text rendering of a compiled tree: one line per node with its type, params and the
blackboard keys it reads and writes; the dataflow edges for the Graphviz drawing.

py_trees' own ascii tree shows names only; an engineer reading a tree with named nodes also
wants to see what each node is (`detect  retry  attempts=3`), how it was configured and
what it passes to the others (`reads /objects/hole/pose`).
"""

from __future__ import annotations

from collections.abc import Iterator

import pydot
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


def add_dataflow(graph: pydot.Dot, tree: CompiledTree) -> None:
    """Draw each blackboard key as a box, an edge from every node that writes it and to
    every node that reads it (dashed: an input the node does without)."""
    names = {tree.root.id: tree.root.name}  # py_trees.display.dot_tree's node names

    def name(node: Behaviour) -> None:
        for child in node.children:
            shown = child.name
            while shown in names.values():
                shown += "*"
            names[child.id] = shown
            name(child)

    name(tree.root)
    keys: set[str] = set()
    for node in tree.root.iterate():
        for b in tree.info(node).ports:
            box = f"key {b.key}"
            if b.key not in keys:
                keys.add(b.key)
                graph.add_node(pydot.Node(box, label=b.key, shape="note", color="blue"))
            if b.port.direction == "output":
                graph.add_edge(pydot.Edge(names[node.id], box, color="blue", label=b.port.name))
            else:
                style = "solid" if b.port.required else "dashed"
                edge = pydot.Edge(box, names[node.id], color="blue", style=style, label=b.port.name)
                graph.add_edge(edge)
