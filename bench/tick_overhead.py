"""Executive overhead: tick cost of a YAML-compiled tree vs the same tree in bare py_trees,
and load + validate time at 100 and 1000 nodes. One run; prints a table and the ratios.

    .venv/bin/python bench/tick_overhead.py   (or `make bench`)

Targets (issue 2): ticking adds at most 10 % over bare py_trees; load + validate takes at
most 20 ms per 100 nodes (py_trees 2.6's XML parser
took 36 ms for 100 on this machine kind; not measured here).
The tick tree visits every node on every tick: reactive composites (no memory) re-tick
from the first child, and the last leaf stays RUNNING.
"""

from __future__ import annotations

import platform
import statistics
import tempfile
import time
from collections.abc import Callable
from importlib.metadata import version
from pathlib import Path

import py_trees
import yaml

from crux.compiler import compile_tree
from crux.runner import Runner

GROUP = 10  # leaves per group


def groups_for(nodes: int) -> int:
    """Groups of (composite + GROUP leaves) under one root: 1 + g * (GROUP + 1) nodes."""
    return (nodes - 1) // (GROUP + 1)


def yaml_tree(nodes: int) -> str:
    groups = []
    g = groups_for(nodes)
    for i in range(g):
        if i % 2 == 0 or i == g - 1:
            leaves: list[object] = ["succeed"] * GROUP
            if i == g - 1:
                leaves[-1] = {"running": {"ticks": 10**6}}
            groups.append({"reactive_sequence": {"name": f"g{i}", "children": leaves}})
        else:
            leaves = [{"fail": {"reason": "probe"}}] * (GROUP - 1) + ["succeed"]
            groups.append({"reactive_fallback": {"name": f"g{i}", "children": leaves}})
    doc = {
        "tree": f"bench{nodes}",
        "root": {"reactive_sequence": {"name": "root", "children": groups}},
    }
    return yaml.safe_dump(doc, sort_keys=False)


def bare_tree(nodes: int) -> py_trees.behaviour.Behaviour:
    """The same shape built directly from py_trees classes."""
    b = py_trees.behaviours
    groups: list[py_trees.behaviour.Behaviour] = []
    g = groups_for(nodes)
    for i in range(g):
        if i % 2 == 0 or i == g - 1:
            kids = [b.Success(f"s{j}") for j in range(GROUP)]
            if i == g - 1:
                kids[-1] = b.Running("r")
            groups.append(py_trees.composites.Sequence(f"g{i}", memory=False, children=kids))
        else:
            kids = [b.Failure(f"f{j}") for j in range(GROUP - 1)] + [b.Success("s")]
            groups.append(py_trees.composites.Selector(f"g{i}", memory=False, children=kids))
    return py_trees.composites.Sequence("root", memory=False, children=groups)


def per_call(fns: dict[str, Callable[[], object]], calls: int, rounds: int) -> dict[str, float]:
    """Median seconds per call of each function; batches are interleaved round-robin so
    that drift (frequency, caches, other load) hits every variant alike."""
    samples: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(rounds):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(calls):
                fn()
            samples[name].append((time.perf_counter() - t0) / calls)
    return {name: statistics.median(s) for name, s in samples.items()}


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        files = {}
        for n in (100, 1000):
            files[n] = Path(tmp) / f"tree{n}.yaml"
            files[n].write_text(yaml_tree(n))
        compiled = compile_tree(files[100])
        count = sum(1 for _ in compiled.root.iterate())
        bare = bare_tree(100)
        assert count == sum(1 for _ in bare.iterate()) == 100, count
        runner = Runner(compile_tree(files[100]), rate=15)
        bt = py_trees.trees.BehaviourTree(bare_tree(100))
        ticks = {
            "bare py_trees, root.tick_once()": bare.tick_once,
            "compiled YAML, root.tick_once()": compiled.root.tick_once,
            "compiled YAML, Runner.tick() (clock + stats + cause)": runner.tick,
            "bare py_trees, BehaviourTree.tick()": bt.tick,
        }
        for fn in ticks.values():  # warm up
            for _ in range(300):
                fn()
        tick_cost = per_call(ticks, calls=500, rounds=15)
        load100 = per_call({"100": lambda: compile_tree(files[100])}, calls=10, rounds=5)["100"]
        load1000 = per_call({"1000": lambda: compile_tree(files[1000])}, calls=2, rounds=5)["1000"]
        load = {100: load100, 1000: load1000}

    base = tick_cost["bare py_trees, root.tick_once()"]
    versions = f"Python {platform.python_version()}, py_trees {version('py_trees')}"
    print(f"machine: {platform.machine()}, {versions}, libyaml {yaml.__with_libyaml__}")
    print("tick cost, 100-node tree, every node visited per tick:")
    for name, cost in tick_cost.items():
        print(f"  {name:55s} {cost * 1e3:7.3f} ms/tick  {cost / base:5.2f}x bare")
    print("load + validate + build (compile_tree):")
    for n, cost in load.items():
        per100 = cost * 1e3 / (n / 100)
        print(f"  {n:5d} nodes  {cost * 1e3:7.2f} ms  ({per100:5.2f} ms per 100 nodes)")


if __name__ == "__main__":
    main()
