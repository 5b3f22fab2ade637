"""Data-collection speed and the p sweep on the Lego collection tree (2 workers by default).

Run: MUJOCO_GL=egl .venv/bin/python bench/collect_speed.py [--episodes 30] [--workers 2]
1. Episodes per minute with K workers at the paper's p = 0.8 (target >= 60 on 2 workers).
2. The p sweep p in {0, 0.3, 0.6, 0.8, 1.0}: collection success rate, mean episode length,
   datapoints per episode (the paper's ablation figure, panel a).
Each run writes a real dataset (in a temporary directory) through `crux.collect.collect`.
Prints markdown rows for bench/RESULTS.md, with the machine's load average, since the
machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from crux.collect import CollectSpec, collect  # noqa: E402
from crux.commands.data import summary  # noqa: E402

TREE = "trees/lego_stack_collect.yaml"
SWEEP = (0.0, 0.3, 0.6, 0.8, 1.0)


def run(p: float, episodes: int, workers: int, root: Path) -> dict[str, float]:
    out = root / f"lego_p{p:g}"
    t0 = time.monotonic()
    collect(CollectSpec(TREE, "lego_stack", {"p": p}), out, episodes, workers=workers)
    wall = time.monotonic() - t0
    s = summary(out)
    return {
        "p": p,
        "episodes": s["episodes"],
        "success_rate": s["success_rate"],
        "mean_length": s["mean_length"],
        "datapoints_per_episode": s["datapoints"] / s["episodes"],
        "wall_s": wall,
        "episodes_per_min": s["episodes"] / wall * 60.0,
        # what 2 unshared cores would give: CPU seconds per episode, both workers busy
        "cpu_s": s["episode_cpu_s"] / s["episodes"],
        "load": os.getloadavg()[0],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--p", type=float, nargs="*", default=list(SWEEP))
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"{args.workers} workers, {args.episodes} episodes per p")  # fmt: skip
    print("| p | episodes | success rate | mean length | datapoints/episode | wall s "
          "| episodes/min | CPU s/episode | load avg |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for p in args.p:
            r = run(p, args.episodes, args.workers, Path(tmp))
            print(f"| {r['p']:g} | {r['episodes']} | {r['success_rate']:.0%} | "
                  f"{r['mean_length']:.1f} | {r['datapoints_per_episode']:.1f} | "
                  f"{r['wall_s']:.1f} | {r['episodes_per_min']:.1f} | {r['cpu_s']:.2f} | "
                  f"{r['load']:.1f} |",
                  flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
