"""Trace write cost: a tree ticking in the simulated cell with and without `TraceWriter`.

    MUJOCO_GL=egl .venv/bin/python bench/trace_overhead.py [--episodes 20]

Target (issue 8): writing the trace costs at most 5 % of tick time. Both ratios are printed:
against the tick's wall time in the simulator (a tick plus its 66-67 physics steps, which
runs ~40x faster than real time, so the strict case) and against the 15 Hz control period
(what a tick may take on hardware). Episodes alternate traced / untraced in one process so
that load from other work hits both; the demo tree runs in the LEGO cell (its leaves are
robot-free stand-ins, the robot holds its pose, so the sim cost is the controller's alone).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import tempfile
import time
from pathlib import Path

import cv2

from behaviours.context import RunContext
from crux.compiler import compile_tree
from crux.problems import Problems
from crux.runner import Runner
from crux.sim_cell import make_sim_robot
from crux.task import load_task
from crux.trace import TraceWriter

ROOT = Path(__file__).resolve().parents[1]
TREE = ROOT / "trees/demo.yaml"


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
    robot = make_sim_robot(dict(spec), 0)
    robot.capture("wrist")  # the first render creates the GL context
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        for i in range(frames):
            rgb = robot.capture("wrist").rgb
            ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
            (Path(tmp) / f"{i}.jpg").write_bytes(jpeg.tobytes())
        return (time.perf_counter() - t) / frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20, help="per variant")
    parser.add_argument(
        "--frames-every", type=int, default=0, help="wrist frame period in ticks (0: none)"
    )
    args = parser.parse_args()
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
