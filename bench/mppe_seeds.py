"""MP & PE success over seeds: run an MP & PE tree in the simulated cell, one trial per seed.

    .venv/bin/python bench/mppe_seeds.py trees/lego_stack_mppe.yaml lego_stack --seeds 10

Prints, per seed, the tree outcome, the ground-truth outcome (read here, as an evaluator,
never by a skill), the failing node and why, robot time and wall time; then the rates.
`crux eval` is the full evaluation (noise levels, reports); this is the quick check.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

from behaviours.context import RunContext  # noqa: E402
from crux.compiler import compile_tree  # noqa: E402
from crux.problems import Problems  # noqa: E402
from crux.runner import Runner, RunStatus  # noqa: E402
from crux.sim_cell import make_sim_robot  # noqa: E402
from crux.task import load_task  # noqa: E402
from sim.sim_robot import SimRobot  # noqa: E402
from skills.perception.registry import ADAPTERS  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tree")
    parser.add_argument("task")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--first", type=int, default=0)
    here = [a for a in ADAPTERS if a != "service"]  # the service adapter needs a url
    parser.add_argument("--adapter", choices=here, default=None)
    args = parser.parse_args()
    successes = partial = tree_ok = 0
    for seed in range(args.first, args.first + args.seeds):
        problems = Problems()
        spec, shown = load_task(args.task, problems)
        if spec is None:
            raise SystemExit("\n".join(map(str, problems)))
        if args.adapter:
            spec["perception"] = {**spec["perception"], "adapter": args.adapter}
        robot = make_sim_robot(spec, seed)
        assert isinstance(robot, SimRobot)
        context = RunContext(robot=robot)
        compiled = compile_tree(args.tree, task=spec, task_file=shown, context=context)
        t0 = time.perf_counter()
        result = Runner(compiled, max_ticks=1800).run()
        wall = time.perf_counter() - t0
        gt = robot.ground_truth.outcome()
        robot.close()  # before the next cell: see tests/support/skills_cell.py
        successes += gt.success
        partial += gt.partial
        tree_ok += result.outcome == RunStatus.SUCCESS
        why = f"{result.failure.path}: {result.failure.reason}" if result.failure else ""
        print(
            f"seed {seed}: tree {result.outcome.value:8s} ground truth "
            f"{'success' if gt.success else 'partial' if gt.partial else 'failure':8s} "
            f"xy {gt.xy_error * 1e3:.2f} mm  robot {result.time:5.1f} s  wall {wall:4.1f} s  {why}",
            flush=True,
        )
    n = args.seeds
    print(f"success {successes}/{n}, partial {partial}/{n}, tree SUCCESS {tree_ok}/{n}")


if __name__ == "__main__":
    main()
