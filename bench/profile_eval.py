"""Where the CPU of one evaluation trial or one collection episode goes (issue 21).

Two steps, because a sampling profiler sees C calls (mj_step, rendering, torch) that a
tracing one distorts: `run` is the workload, sampled by py-spy (installed by hand, not a
project dependency); `breakdown` sorts py-spy's raw stacks into the issue's categories.

    py-spy record -r 250 -f raw -o lego.txt -- \
        .venv/bin/python bench/profile_eval.py run eval trees/lego_stack.yaml lego_stack
    py-spy record -r 250 -f raw -o collect.txt -- \
        .venv/bin/python bench/profile_eval.py run collect trees/lego_stack_collect.yaml lego_stack
    .venv/bin/python bench/profile_eval.py breakdown lego.txt

`run` does one warm-up trial (or episode) first, as a worker has done by its second trial
(imports, first GL context, first mesh model), then the measured one (seed 0, the 6 mm
protocol: oracle perception, uniform 6 mm / 2 deg planar noise); `breakdown` counts only the
samples under the measured call and prints the one-off start-up (imports, warm-up) apart.
A sample is charged to the innermost frame that matches a rule (`RULES`, first rule wins).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

MEASURED = "measured"  # the name of the function whose samples are the measured trial

# (category, substrings of a py-spy frame "function (file:line)"): the innermost frame that
# matches a rule decides (first rule wins; relinearise sits inside _physics); only where none
# does, the innermost frame matching a BROAD rule.
RULES: list[tuple[str, tuple[str, ...]]] = [
    ("imports", ("<module> (", "_find_and_load (")),
    ("controller re-linearisation", ("CartesianImpedanceController.relinearise",)),
    ("physics (mj_step)", ("SimRobot._physics",)),
    ("physics (mj_forward)", ("SimRobot._sync",)),
    ("rendering (wrist RGB-D)", ("CameraRig.",)),
    ("observation (crop)", ("crop_region",)),
    ("policy and Q inference", ("Policy.act_q",)),
    ("policy load", ("Policy.__init__", "load_policy")),
    ("perception (oracle: renders, noise)", ("OracleAdapter.",)),
    ("perception (mesh symmetries, models)", ("skills/perception/",)),
    ("trace", ("crux/trace.py",)),
    ("safety envelope", ("skills/safety.py",)),
    ("robot state, F/T", ("SimRobot.state", "FTSensor.", "SimRobot._grasping")),
    ("reachability / IK (pinocchio)", ("skills/reach.py",)),
    (
        "cell build, reset, settle",
        ("sim/cell.py", "SimRobot.__init__", "SimRobot.reset", "sim/scenes/", "build_cell"),
    ),  # fmt: skip
    (
        "tree compile",
        (
            "crux/compiler/",
            "crux/yaml_source.py",
            "crux/references.py",
            "crux/task.py",
            "behaviours/constructs.py",
            "behaviours/registry.py",
        ),
    ),  # fmt: skip
    ("garbage collection between runs", ("settle_heap",)),
    ("evaluator (ground truth, audit)", ("_run.<locals>.on_tick", "Audit.", "GroundTruth.")),
    ("dataset episode", ("skills/learning/dataset.py", "Explore.episode")),
]
BROAD: list[tuple[str, tuple[str, ...]]] = [
    ("tree tick (runner, py_trees)", ("crux/runner.py", "py_trees/")),
    ("leaves and skills (Python)", ("behaviours/", "skills/")),
]


def category(frames: list[str]) -> str:
    for rules in (RULES, BROAD):
        for frame in reversed(frames):
            for name, keys in rules:
                if any(k in frame for k in keys):
                    return name
    return "other Python"


def breakdown(path: Path, rate: float) -> None:
    measured: Counter[str] = Counter()
    outside = 0
    for line in path.read_text().splitlines():
        stack, _, count = line.rpartition(" ")
        if not stack or not count.isdigit():
            continue  # a frame name py-spy split over lines
        frames = stack.split(";")
        n = int(count)
        inside = [i for i, f in enumerate(frames) if f.startswith(f"{MEASURED} (")]
        if inside:
            measured[category(frames[inside[0] + 1 :])] += n
        else:
            outside += n
    total = sum(measured.values())
    print(f"samples: {total} in the measured run ({total / rate:.2f} s at {rate:g} Hz), "
          f"{outside} outside it (start-up, warm-up: {outside / rate:.2f} s)")  # fmt: skip
    print("| where | share | s |")
    print("|---|---|---|")
    for name, n in measured.most_common():
        print(f"| {name} | {100 * n / total:.1f} % | {n / rate:.2f} |")


def measured(work: Callable[[int], object], seed: int) -> object:
    """The measured call: `breakdown` finds its samples by this function's name."""
    return work(seed)


def run(kind: str, tree: str, task: str, seed: int, warmup: int) -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    if kind == "eval":
        from crux.evaluation.trial import TrialSpec, run_trial

        noise = {"distribution": "uniform", "trans_mm": 6.0, "rot_deg": 2.0, "axes": "planar"}
        overrides = {"perception": {"adapter": "oracle", "noise": noise}}

        def work(s: int) -> object:
            return run_trial(TrialSpec(tree=tree, task=task, seed=s, overrides=overrides))
    else:
        from crux.collect import CollectSpec, EpisodeRunner

        runner = EpisodeRunner(CollectSpec(tree, task))
        work = runner.run
    work(warmup)
    t, cpu = time.perf_counter(), time.process_time()
    result = measured(work, seed)
    what = getattr(result, "outcome", None) or getattr(result, "reason", "") or "recorded"
    print(f"{kind} {tree} seed {seed}: {time.perf_counter() - t:.2f} s wall, "
          f"{time.process_time() - cpu:.2f} s CPU; {what}", file=sys.stderr)  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="step", required=True)
    r = sub.add_parser("run")
    r.add_argument("kind", choices=("eval", "collect"))
    r.add_argument("tree")
    r.add_argument("task")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--warmup-seed", type=int, default=1000)
    b = sub.add_parser("breakdown")
    b.add_argument("raw", type=Path)
    b.add_argument("--rate", type=float, default=250.0, help="py-spy's -r")
    args = parser.parse_args()
    if args.step == "run":
        run(args.kind, args.tree, args.task, args.seed, args.warmup_seed)
    else:
        breakdown(args.raw, args.rate)


if __name__ == "__main__":
    main()
