"""Text rendering of a compiled tree: one line per node with its type and params.

py_trees' own ascii tree shows names only; an engineer reading a tree with named nodes also
wants to see what each node is (`detect  retry  attempts=3`) and how it was configured.
"""

from __future__ import annotations

from collections.abc import Iterator

from py_trees.behaviour import Behaviour

from crux.compiler import CompiledTree


def text_tree(tree: CompiledTree) -> str:
    return "\n".join(_lines(tree, tree.root, "", "")) + "\n"


def _lines(tree: CompiledTree, node: Behaviour, lead: str, indent: str) -> Iterator[str]:
    info = tree.info(node)
    label = f"{node.name}  {info.type}" if info.type != node.name else node.name
    label += "".join(f"  {k}={v!r}" for k, v in info.params.items())
    yield f"{lead}{label}"
    for i, child in enumerate(node.children):
        last = i == len(node.children) - 1
        yield from _lines(
            tree,
            child,
            indent + ("└── " if last else "├── "),
            indent + ("    " if last else "│   "),
        )
