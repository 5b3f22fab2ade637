"""MP & PE baseline under pose noise: success and partial success of the planning-only trees
on both tasks, perceiving through the oracle adapter at several pose-noise levels.

    MUJOCO_GL=egl .venv/bin/python bench/mppe_noise.py --trials 50 --seed 0 --workers 2
    MUJOCO_GL=egl .venv/bin/python bench/mppe_noise.py --trials 50 --seed 50 --workers 2
    .venv/bin/python bench/mppe_noise.py --summarise

Each (task, level, seed) batch is one `crux eval` run folder under `--out`; trial i of a
batch uses seed + i, so batches with disjoint seed ranges add up (the second command above
brings each cell to 100 trials) and a finished batch is skipped when rerun. `--summarise`
merges every batch into one table (markdown, for bench/RESULTS.md) and `noise_sweep.png`.
Others edit the working tree while a sweep runs and every batch spawns fresh workers that
import the code then: run it from an export of one commit and say which in RESULTS.md:

    git archive HEAD | tar -x -C /tmp/src && cd /tmp/src && PYTHONPATH=$PWD MUJOCO_GL=egl \
        /work/main/.venv/bin/python bench/mppe_noise.py --out /work/main/runs/mppe_noise-$COMMIT

Noise level L means Gaussian noise with sigma L mm per translation axis and L degrees per
rotation axis (rotation vector, base frame).
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from pathlib import Path

from crux.evaluation.campaign import Evaluation, evaluate
from crux.evaluation.report import wilson
from crux.evaluation.trial import TrialSpec

TREES = {"lego_stack": "trees/lego_stack_mppe.yaml", "peg_in_hole": "trees/peg_insert_mppe.yaml"}
LEVELS = (0.0, 2.0, 6.0, 12.0)


def batch_dir(out: Path, task: str, level: float, seed: int, trials: int) -> Path:
    return out / f"{task}-{level:g}mm-seed{seed}-n{trials}"


def run(args: argparse.Namespace) -> None:
    for task in args.tasks:
        for level in args.levels:
            folder = batch_dir(args.out, task, level, args.seed, args.trials)
            if (folder / "results.json").is_file():
                print(f"skip {folder} (done)", flush=True)
                continue
            noise = {"distribution": "gaussian", "trans_mm": level, "rot_deg": level}
            perception = {"adapter": "oracle", "noise": noise}
            base = TrialSpec(
                tree=TREES[task],
                task=task,
                seed=args.seed,
                overrides={"perception": perception},
                max_ticks=args.max_ticks,
            )
            command = (
                f"bench/mppe_noise.py --trials {args.trials} --seed {args.seed} "
                f"--workers {args.workers} (task {task}, level {level:g})"
            )
            t = time.perf_counter()
            doc = evaluate(Evaluation(base, args.trials, args.workers, perception, command), folder)
            s = doc["summary"]
            print(
                f"{task} {level:g} mm: {s['success']}/{s['trials']} success, "
                f"{s['partial']} partial, {s['errors']} errors, "
                f"{time.perf_counter() - t:.0f} s",
                flush=True,
            )


def summarise(out: Path) -> str:
    """One markdown table over all batches under `out`, and out/noise_sweep.png."""
    rows: dict[tuple[str, float], list[dict]] = defaultdict(list)
    seeds: dict[tuple[str, float], set[int]] = defaultdict(set)
    wall: dict[tuple[str, float], float] = defaultdict(float)
    for path in sorted(out.glob("*/results.json")):
        doc = json.loads(path.read_text())
        task = Path(doc["task"]).name
        key = (task, float(doc["noise"]["trans_mm"]))
        for r in doc["rows"]:
            if r["seed"] not in seeds[key]:  # overlapping batches count each seed once
                seeds[key].add(r["seed"])
                rows[key].append(r)
        wall[key] += doc["timing"]["wall_s"]
    lines = [
        "| task | noise (mm / deg) | trials | success | 95 % CI | partial | success or partial "
        "| tree failures (top cause) | peak F median N | cycle time median s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (task, level), rs in sorted(rows.items()):
        n = len(rs)
        ok = sum(r["success"] for r in rs)
        part = sum(r["partial"] for r in rs)
        lo, hi = wilson(ok, n)
        causes: dict[str, int] = defaultdict(int)
        for r in rs:
            if r["outcome"] != "success" and r["failed_node"]:
                causes[r["failed_node"]] += 1
        top = max(causes.items(), key=lambda kv: kv[1]) if causes else ("-", 0)
        forces = sorted(r["max_force_n"] for r in rs)
        times = sorted(r["cycle_time_s"] for r in rs)
        lines.append(
            f"| {task} | {level:g} | {n} | {100 * ok / n:.0f} % | {100 * lo:.0f}-{100 * hi:.0f} % "
            f"| {100 * part / n:.0f} % | {100 * (ok + part) / n:.0f} % "
            f"| {sum(r['outcome'] != 'success' for r in rs)} ({top[0]}: {top[1]}) "
            f"| {forces[n // 2]:.1f} | {times[n // 2]:.1f} |"
        )
    _plot(rows, out / "noise_sweep.png")
    return "\n".join(lines)


def _plot(rows: dict[tuple[str, float], list[dict]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    for task in sorted({t for t, _ in rows}):
        levels = sorted(lv for t, lv in rows if t == task)
        rate = [100 * sum(r["success"] for r in rows[(task, lv)]) / len(rows[(task, lv)])
                for lv in levels]  # fmt: skip
        either = [
            100
            * sum(r["success"] or r["partial"] for r in rows[(task, lv)])
            / len(rows[(task, lv)])
            for lv in levels
        ]
        (line,) = ax.plot(levels, rate, "o-", label=f"{task} success")
        ax.plot(levels, either, "s--", color=line.get_color(), label=f"{task} success or partial")
    ax.set_xlabel("pose noise sigma (mm per axis, and deg per axis)")
    ax.set_ylabel("%")
    ax.set_ylim(-3, 103)
    ax.set_title("MP & PE under oracle pose noise")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--trials", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--max-ticks", type=int, default=1800)
    p.add_argument("--tasks", type=lambda s: s.split(","), default=list(TREES))
    p.add_argument("--levels", type=lambda s: [float(v) for v in s.split(",")], default=LEVELS)
    p.add_argument("--out", type=Path, default=Path("runs/mppe_noise"))
    p.add_argument("--summarise", action="store_true", help="only merge and print the table")
    args = p.parse_args()
    if not args.summarise:
        run(args)
    print(summarise(args.out))


if __name__ == "__main__":
    main()
