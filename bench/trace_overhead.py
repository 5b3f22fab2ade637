"""Trace write cost: a tree ticking in the simulated cell with and without `TraceWriter`,
and what `crux eval --trace` costs per trial with and without wrist frames.

    MUJOCO_GL=egl .venv/bin/python bench/trace_overhead.py [--episodes 20]
    MUJOCO_GL=egl .venv/bin/python bench/trace_overhead.py --eval-trials 15 [--rounds 2]

Target (issue 8): writing the trace costs at most 5 % of tick time. Both ratios are printed:
against the tick's wall time in the simulator (a tick plus its 66-67 physics steps, which
runs ~40x faster than real time, so the strict case) and against the 15 Hz control period
(what a tick may take on hardware). Episodes alternate traced / untraced in one process so
that load from other work hits both; the demo tree runs in the LEGO cell (its leaves are
robot-free stand-ins, the robot holds its pose, so the sim cost is the controller's alone).

`--eval-trials N` (issue 26: a traced evaluation costs at most 5 % more than an untraced one
with frames off): N seeds of `trees/lego_stack_mppe.yaml` on lego_stack with `--noise 6,2`,
each run as `crux eval --workers 1` runs a trial (`run_trial` in this process) untraced,
`--trace --trace-frames off` and `--trace`, the three in a rotating order per seed; CPU
seconds (getrusage, every thread) and wall per trial, each mode's trials appending to its
own trace file as one evaluation's do, a file that holds `--before` trials already (trial 0's
rows copied: the 1000-trial evaluation of the issue). Beside the ratios, the CPU time spent
in `TraceWriter` itself (the thread's time in its open, record and close), which the load of
other work does not blur. The rows of the three modes must be the same.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import sqlite3
import statistics
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import cv2

import crux.trace
from behaviours.context import RunContext
from crux.compiler import compile_tree
from crux.evaluation.trial import TrialSpec, run_trial
from crux.problems import Problems
from crux.runner import Runner
from crux.sim_cell import make_sim_robot
from crux.task import load_task
from crux.trace import TraceWriter
from skills.robot import RobotState

ROOT = Path(__file__).resolve().parents[1]
TREE = ROOT / "trees/demo.yaml"
EVAL_TREE = "trees/lego_stack_mppe.yaml"
NOISE = {"distribution": "gaussian", "trans_mm": 6.0, "rot_deg": 2.0, "axes": "all"}
MODES: dict[str, dict[str, Any]] = {  # what `crux eval` is given
    "untraced": {},
    "--trace --trace-frames off": {"trace": True, "trace_frames": 0},
    "--trace (a frame every 15 ticks)": {"trace": True},
}
TRIAL_TABLES = ("nodes", "ticks", "status_changes", "blackboard", "frames")


def episode(task: dict, trace: Path | None, frames_every: int) -> tuple[float, int, float, float]:
    """Wall time of `Runner.run()`, its ticks, and the time in the robot's `state()` after
    each tick and in `record` given that state (as `crux eval` calls it)."""
    robot = make_sim_robot(task, 0)
    runner = Runner(compile_tree(TREE, context=RunContext(robot=robot, task=task)))
    spent = [0.0, 0.0]
    writer = TraceWriter(trace, runner, frames_every=frames_every) if trace else None
    if writer is not None:

        def on_tick(r: Runner) -> None:
            t0 = time.perf_counter()
            state = robot.state()
            t1 = time.perf_counter()
            writer.record(r, state)
            spent[0] += t1 - t0
            spent[1] += time.perf_counter() - t1

        runner.on_tick = on_tick
    t0 = time.perf_counter()
    result = runner.run()
    wall = time.perf_counter() - t0
    if writer is not None:
        writer.close()
    return wall, result.ticks, spent[0], spent[1]


def frame_cost(frames: int = 20) -> float:
    """Seconds per wrist frame (capture + JPEG + file), the renderer already warm."""
    spec, _ = load_task("lego_stack", Problems())
    assert spec is not None
    robot = make_sim_robot(dict(spec), 0)
    robot.capture("wrist")  # the first render creates the GL context
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        for i in range(frames):
            rgb = robot.capture("wrist").rgb
            ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
            (Path(tmp) / f"{i}.jpg").write_bytes(jpeg.tobytes())
        return (time.perf_counter() - t) / frames


def cpu_s() -> float:
    use = resource.getrusage(resource.RUSAGE_SELF)
    return use.ru_utime + use.ru_stime


class TimedWriter(TraceWriter):
    """`TraceWriter` adding up the CPU time of the thread that runs it (open, record, close)."""

    spent_s = 0.0

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        t = time.thread_time()
        super().__init__(*args, **kwargs)
        TimedWriter.spent_s += time.thread_time() - t

    def record(self, runner: Runner, state: RobotState | None = None) -> None:
        t = time.thread_time()
        super().record(runner, state)
        TimedWriter.spent_s += time.thread_time() - t

    def close(self) -> None:
        t = time.thread_time()
        super().close()
        TimedWriter.spent_s += time.thread_time() - t


def prefill(trace: Path, trials: int) -> None:
    """Copy trial 0's rows until the file holds `trials` trials: a long evaluation's file."""
    db = sqlite3.connect(trace)
    for table in TRIAL_TABLES:
        cols = [r[1] for r in db.execute(f"PRAGMA table_info({table})") if r[1] != "trial"]
        db.executemany(
            f"INSERT INTO {table} (trial, {', '.join(cols)}) "
            f"SELECT ?, {', '.join(cols)} FROM {table} WHERE trial = 0",
            [(i,) for i in range(1, trials)],
        )
    db.executemany("INSERT INTO trials VALUES (?, NULL)", [(i,) for i in range(1, trials)])
    db.commit()
    db.close()


def eval_cost(seeds: int, rounds: int, before: int) -> None:
    """Print per mode the CPU and wall seconds of `rounds` x `seeds` seeded trials appended to
    trace files of `before` trials, and their ratios."""
    base = TrialSpec(tree=str(ROOT / EVAL_TREE), task="lego_stack", seed=0,
                     overrides={"perception": {"adapter": "oracle", "noise": NOISE}})  # fmt: skip
    names = list(MODES)
    cpu: dict[str, list[float]] = {m: [] for m in names}
    wall: dict[str, list[float]] = {m: [] for m in names}
    rows: dict[str, list[dict]] = {m: [] for m in names}
    writer: dict[str, float] = dict.fromkeys(names, 0.0)
    load = os.getloadavg()[0]
    crux.trace.TraceWriter = TimedWriter  # type: ignore[misc]  # what run_trial opens
    with tempfile.TemporaryDirectory() as tmp:
        folders = [Path(tmp) / str(k) for k in range(len(names))]
        for m, folder in zip(names, folders, strict=True):  # warm-up, and trial 0 of the file
            folder.mkdir()
            run_trial(replace(base, seed=10_000, run_dir=str(folder), **MODES[m]))
            if MODES[m] and before > 1:
                prefill(folder / "trace.sqlite", before)
        sizes = [(f / "trace.sqlite").stat().st_size / 1e6 for f in folders[1:]]
        for i in range(seeds * rounds):
            k = i % len(names)  # each mode first, second, third in turn
            for m in names[k:] + names[:k]:
                index = max(before, 1) + i
                folder = folders[names.index(m)]
                spec = replace(base, seed=i % seeds, index=index, run_dir=str(folder), **MODES[m])
                c, w, inside = cpu_s(), time.perf_counter(), TimedWriter.spent_s
                rows[m].append(run_trial(spec).row())
                wall[m].append(time.perf_counter() - w)
                cpu[m].append(cpu_s() - c)
                writer[m] += TimedWriter.spent_s - inside
        trace_mb = [(f / "trace.sqlite").stat().st_size / 1e6 for f in folders[1:]]
        frames = len(list((folders[2] / "frames").glob("*.jpg")))
    print(f"{platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} "
          f"CPUs, Python {platform.python_version()}; load average {load:.1f} at the start, "
          f"{os.getloadavg()[0]:.1f} at the end")  # fmt: skip
    print(f"{EVAL_TREE}, lego_stack, --noise 6,2, seeds 0-{seeds - 1} x {rounds} rounds, "
          f"one process; traces appended to files of {max(before, 1)} trials "
          f"({sizes[0]:.1f} MB, {sizes[1]:.1f} MB)")  # fmt: skip
    same = all(rows[m] == rows["untraced"] for m in names)
    outcomes = sorted({r["outcome"] for r in rows["untraced"]})
    print(f"rows identical in the three modes: {same}; outcomes {outcomes}; "
          f"{sum(r['ticks'] for r in rows['untraced'])} ticks per mode")  # fmt: skip
    for m in names[1:]:
        for a, b in zip(rows["untraced"], rows[m], strict=True):
            if a != b:
                print(f"  {m}, seed {a['seed']}: " + ", ".join(
                    f"{k} {a[k]} untraced, {b[k]} traced" for k in a if a[k] != b[k]))  # fmt: skip
    print(f"trace files at the end: {trace_mb[0]:.1f} MB without frames, {trace_mb[1]:.1f} MB "
          f"with, {frames} frame files")  # fmt: skip
    print("| mode | CPU s | ratio | per-trial CPU ratio, median (min-max) | in TraceWriter | "
          "wall s | ratio |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    plain = sum(cpu["untraced"])
    for m in names:
        per = [a / b for a, b in zip(cpu[m], cpu["untraced"], strict=True)]
        print(f"| {m} | {sum(cpu[m]):.2f} | {sum(cpu[m]) / plain:.3f} | "
              f"{statistics.median(per):.3f} ({min(per):.3f}-{max(per):.3f}) | "
              f"{writer[m]:.2f} s, {100 * writer[m] / plain:.1f} % | "
              f"{sum(wall[m]):.2f} | {sum(wall[m]) / sum(wall['untraced']):.3f} |")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20, help="per variant")
    parser.add_argument(
        "--frames-every", type=int, default=0, help="wrist frame period in ticks (0: none)"
    )
    parser.add_argument(
        "--eval-trials", type=int, default=0, help="N seeds: crux eval's trial cost instead"
    )
    parser.add_argument("--rounds", type=int, default=1, help="--eval-trials: times each seed")
    parser.add_argument(
        "--before", type=int, default=1000, help="--eval-trials: trials already in the trace"
    )
    args = parser.parse_args()
    if args.eval_trials:
        eval_cost(args.eval_trials, args.rounds, args.before)
        return
    spec, _ = load_task("lego_stack", Problems())
    assert spec is not None
    task = dict(spec)
    plain: list[float] = []
    traced: list[float] = []
    state: list[float] = []
    record: list[float] = []
    ticks = 0
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.episodes):
            wall, ticks, _, _ = episode(task, None, 0)
            plain.append(wall / ticks)
            wall, ticks, read, spent = episode(
                task, Path(tmp) / f"trace-{i}.sqlite", args.frames_every
            )
            traced.append(wall / ticks)
            state.append(read / ticks)
            record.append(spent / ticks)
    period = 1 / 15
    p, t, s, r = (statistics.median(x) for x in (plain, traced, state, record))
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"frames every {args.frames_every} ticks (0: none); {frame_cost() * 1e3:.2f} ms/frame")
    print(f"{args.episodes} episodes per variant, {ticks} ticks each ({TREE.name}, lego_stack)")
    print(f"tick wall time, untraced: {p * 1e3:.3f} ms (median per episode)")
    print(f"tick wall time, traced:   {t * 1e3:.3f} ms")
    print(f"robot.state() per tick:   {s * 1e6:.1f} us (crux eval shares it with its observers)")
    print(f"record(state) per tick:   {r * 1e6:.1f} us")
    print(f"record / untraced sim tick: {100 * r / p:.2f} %")
    print(f"(traced - untraced) / untraced: {100 * (t - p) / p:.2f} %")
    print(f"(state + record) / untraced sim tick: {100 * (s + r) / p:.2f} %")
    print(f"(state + record) / 15 Hz period: {100 * (s + r) / period:.3f} %")


if __name__ == "__main__":
    main()
