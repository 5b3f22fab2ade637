"""CPU seconds per evaluation trial and per collection episode, one commit against another
in the same run (issue 21), and the wall time of the commands that only read files.

    MUJOCO_GL=egl .venv/bin/python bench/eval_speed.py --old REV [--new HEAD] [--trials 6] [--mppe]
    MUJOCO_GL=egl .venv/bin/python bench/eval_speed.py --old REV --outcomes 200 --out DIR

Each revision is checked out with `git worktree add --detach` (under --work) and runs with its
own PYTHONPATH and this checkout's venv. Per revision and workload, one `crux eval` (the 6 mm
protocol: --noise 6,2 --noise-dist uniform --noise-axes planar, --workers 1) or one
`crux collect` process; CPU seconds are the children's getrusage (user + system, all threads:
robust to a shared machine, unlike wall time). Old and new alternate, workload by workload.
Per trial = the process's CPU / N, start-up (imports, first context) included; the
marginal column, (CPU(N) - CPU(1)) / (N - 1) from a second 1-trial run, leaves it out.

--outcomes N runs N seeds (0..N-1) of the learned Lego and peg trees (or of the --tree ones:
any of EVALS, the MP & PE trees included, at the same 6 mm protocol) on both revisions and
compares every row (success, outcome, errors, forces, cycle time: all but wall time).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = ROOT / ".venv" / "bin" / "python"
NOISE = ["--noise", "6,2", "--noise-dist", "uniform", "--noise-axes", "planar"]
EVALS = {
    "learned lego": ("trees/lego_stack.yaml", "lego_stack"),
    "learned peg": ("trees/peg_insert.yaml", "peg_in_hole"),
    "MP & PE lego": ("trees/lego_stack_mppe.yaml", "lego_stack"),
    "MP & PE peg": ("trees/peg_insert_mppe.yaml", "peg_in_hole"),
}
COLLECT = ("trees/lego_stack_collect.yaml", "lego_stack")
READERS = {
    "crux --help": ["--help"],
    "crux validate": ["validate", "trees/lego_stack.yaml", "--task", "lego_stack"],
    "crux show": ["show", "trees/lego_stack.yaml", "--task", "lego_stack"],
    "crux schema": ["schema"],
}
ENTRY = "from crux.__main__ import main; main()"  # the console script, from the worktree


def checkout(rev: str, work: Path) -> tuple[Path, str]:
    commit = subprocess.run(["git", "rev-parse", "--short", rev], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout.strip()  # fmt: skip
    tree = work / commit
    if not tree.exists():
        subprocess.run(["git", "worktree", "add", "--detach", str(tree), commit], cwd=ROOT,
                       check=True, capture_output=True)  # fmt: skip
    return tree, commit


def crux(tree: Path, args: list[str]) -> tuple[float, float, int]:
    """(CPU s of the child, wall s, exit code) of `crux ARGS` run from `tree`."""
    env = {**os.environ, "PYTHONPATH": str(tree), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run([str(PYTHON), "-c", ENTRY, *args], cwd=tree, env=env,
                          capture_output=True, text=True, check=False)  # fmt: skip
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 1):
        sys.exit(f"crux {' '.join(args)} in {tree}: exit {done.returncode}\n{done.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall, done.returncode


def eval_args(tree: str, task: str, trials: int, out: Path, seed: int = 0) -> list[str]:
    return ["eval", tree, "--task", task, "--trials", str(trials), "--seed", str(seed),
            *NOISE, "--workers", "1", "--out", str(out)]  # fmt: skip


def speed(revs: list[tuple[Path, str]], trials: int, episodes: int, tmp: Path, mppe: bool) -> None:
    rows: dict[str, dict[str, tuple[float, float]]] = {}
    for name, (tree, task) in EVALS.items():
        if name.startswith("MP & PE") and not mppe:
            continue
        for src, commit in revs:
            cpu_n, wall_n, _ = crux(src, eval_args(tree, task, trials, tmp / f"{commit}-{name}"))
            cpu_1, _, _ = crux(src, eval_args(tree, task, 1, tmp / f"{commit}-{name}-1"))
            rows.setdefault(name, {})[commit] = (cpu_n / trials, (cpu_n - cpu_1) / (trials - 1))
            print(f"  {name} @ {commit}: {cpu_n:.1f} s CPU for {trials} trials, "
                  f"{wall_n:.1f} s wall; 1 trial: {cpu_1:.1f} s CPU", flush=True)  # fmt: skip
    name = "collect lego"
    for src, commit in revs:
        out = tmp / f"{commit}-collect"
        args = ["collect", COLLECT[0], "--task", COLLECT[1], "--episodes"]
        cpu_n, wall_n, _ = crux(src, [*args, str(episodes), "--out", str(out)])
        cpu_1, _, _ = crux(src, [*args, "1", "--out", str(out) + "-1"])
        rows.setdefault(name, {})[commit] = (cpu_n / episodes, (cpu_n - cpu_1) / (episodes - 1))
        print(f"  {name} @ {commit}: {cpu_n:.1f} s CPU for {episodes} episodes, "
              f"{wall_n:.1f} s wall; 1 episode: {cpu_1:.1f} s CPU", flush=True)  # fmt: skip
    old, new = revs[0][1], revs[-1][1]
    print(f"\n| workload | CPU s per run @ {old} | @ {new} | ratio | marginal @ {old} | "
          f"@ {new} | ratio |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for name, by in rows.items():
        (o, om), (n, nm) = by[old], by[new]
        print(f"| {name} | {o:.2f} | {n:.2f} | **{o / n:.2f}x** | {om:.2f} | {nm:.2f} | "
              f"{om / nm:.2f}x |")  # fmt: skip
    print(f"\n| command | wall s @ {old} | @ {new} | CPU s @ {old} | @ {new} |")
    print("|---|---|---|---|---|")
    for name, args in READERS.items():
        cells = [crux(src, args) for src, _ in revs for _ in range(2)]  # the second of two
        (oc, ow, _), (nc, nw, _) = cells[1], cells[3]
        print(f"| `{name}` | {ow:.2f} | {nw:.2f} | {oc:.2f} | {nc:.2f} |")


def outcomes(revs: list[tuple[Path, str]], seeds: int, out: Path, trees: list[str]) -> None:
    for name in trees:
        tree, task = EVALS[name]
        got = {}
        for src, commit in revs:
            folder = out / f"{name.replace(' ', '_')}-{commit}"
            cpu, wall, _ = crux(src, eval_args(tree, task, seeds, folder))
            rows = json.loads((folder / "results.json").read_text())["rows"]
            got[commit] = {r["seed"]: r for r in rows}
            ok = sum(r["success"] for r in rows)
            print(f"  {name} @ {commit}: {ok}/{len(rows)} success, {cpu:.0f} s CPU "
                  f"({cpu / seeds:.2f} per trial), {wall:.0f} s wall", flush=True)  # fmt: skip
        a, b = got[revs[0][1]], got[revs[-1][1]]
        flips = [s for s in a if a[s]["success"] != b[s]["success"]]
        differ = [s for s in a if a[s] != b[s]]
        print(f"{name}: {len(a)} seeds, success differs on {len(flips)} {flips}, "
              f"any row field differs on {len(differ)} {differ[:20]}")  # fmt: skip
        for s in differ[:5]:
            print(f"  seed {s}: " + ", ".join(f"{k} {a[s][k]} -> {b[s][k]}"
                                              for k in a[s] if a[s][k] != b[s][k]))  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", required=True, help="the commit before the change")
    parser.add_argument("--new", default="HEAD")
    parser.add_argument("--trials", type=int, default=6, help="per eval workload")
    parser.add_argument("--episodes", type=int, default=6, help="collection episodes")
    parser.add_argument("--mppe", action="store_true", help="also the MP & PE trees")
    parser.add_argument("--outcomes", type=int, default=0, help="seeds per tree (see --tree)")
    parser.add_argument("--tree", action="append", choices=list(EVALS),
                        help="--outcomes of this tree only (repeatable; default: the two "
                        "learned ones)")  # fmt: skip
    parser.add_argument("--out", type=Path, default=None, help="run folders (--outcomes)")
    parser.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "eval_speed")
    args = parser.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    revs = [checkout(args.old, args.work), checkout(args.new, args.work)]
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}, load average {os.getloadavg()[0]:.1f} at the start; "
          f"old {revs[0][1]}, new {revs[1][1]}", flush=True)  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        if args.outcomes:
            outcomes(
                revs,
                args.outcomes,
                args.out or Path(tmp),
                args.tree or ["learned lego", "learned peg"],
            )
        else:
            speed(revs, args.trials, args.episodes, Path(tmp), args.mppe)
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
