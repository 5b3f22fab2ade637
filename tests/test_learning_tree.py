"""The shipped Lego policy in its tree, in the simulated cell: the learned insert runs under
the hybrid controller and puts a fresh Q on the blackboard every tick for q_success."""

from __future__ import annotations

import math

import py_trees
from skills_cell import ROOT, robot, task
from torch_threads import one_thread  # noqa: F401 (autouse fixture)

from behaviours.context import RunContext
from behaviours.learned import LearnedInsert, q_key
from crux.compiler import compile_tree
from crux.runner import Runner, preorder


def test_lego_tree_runs_the_learned_insert_with_q_every_tick() -> None:
    data, _ = task("lego_stack")
    # 6 mm of planar estimate error: the insert has to correct it, so it runs for a while
    # (exact estimates let the shipped policy succeed within 3 ticks)
    noise = {"distribution": "uniform", "trans_mm": 6.0, "axes": "planar"}
    data["perception"] = {**data["perception"], "adapter": "oracle", "noise": noise}
    context = RunContext(robot=robot("lego_stack", seed=0))
    tree = ROOT / "trees" / "lego_stack.yaml"
    policy = str(ROOT / "policies" / "lego_stack")
    compiled = compile_tree(tree, task=data, context=context, params={"policy": policy})
    inserts = [n for n in preorder(compiled.root) if isinstance(n, LearnedInsert)]
    qs: list[float] = []

    def watch(runner: Runner) -> None:  # Q of each tick on which the learned insert ran on
        q = py_trees.blackboard.Blackboard.storage.get(q_key("brick"))
        running = any(n.status == py_trees.common.Status.RUNNING for n in inserts)
        if running and q is not None and not math.isnan(q):
            qs.append(float(q))

    Runner(compiled, max_ticks=400, on_tick=watch).run()
    assert len(qs) >= 5, "the learned insert never ran"
    assert len(set(qs)) > len(qs) // 2  # recomputed on each tick, not a stale value
