"""The FR3 backend's 1 kHz loop: period jitter and compute time, in its thread, with the tree's
thread idle and busy (fr3/robot.py, "Where the loop runs").

    MUJOCO_GL=egl .venv/bin/python bench/fr3_loop.py [--seconds 5] [--franka-sim]

Against the stand-in plant paced to the wall clock's 1 ms ticks (fr3/standin.py, realtime),
and with --franka-sim against the protocol server through pylibfranka (its packets pace the
loop, as a robot's do). "busy": the main thread meanwhile does a tree's work: Python and
numpy, and a wrist-camera render every 1/15 s. Each row: the loop's period (between two
readOnce returns) and compute time (readOnce return to the torques built), p50/p99/max in ms,
and the cycles later than 1.5 ms (the backend's missed-cycle bound).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "support"))

from fr3.robot import FR3Robot, LoopConfig  # noqa: E402
from fr3.standin import standin_robot  # noqa: E402
from sim.sim_robot import SimRobot  # noqa: E402

# measuring, not stopping: every limit off but the ones a run needs
MEASURE = LoopConfig(handle_signals=False, max_cycle_s=10.0, stale_after_s=10.0, pause_hold_s=60)


def tree_work(seconds: float, capture: Any) -> None:
    """What a tree's thread does between steps, on this (the main) thread, whose GL context
    the renders need: Python, numpy, a render at 15 Hz."""
    end = time.perf_counter() + seconds
    next_frame = time.perf_counter()
    a = np.random.default_rng(0).normal(size=(64, 64))
    while time.perf_counter() < end:
        for _ in range(200):
            a = np.tanh(a @ a.T * 1e-3)
        _ = sum(i * i for i in range(2000))
        if time.perf_counter() >= next_frame:
            capture()
            next_frame += 1 / 15


def measure(robot: FR3Robot, seconds: float, busy: bool, capture: Any) -> dict[str, Any]:
    robot.stats.reset()
    if busy:
        tree_work(seconds, capture)
    else:
        time.sleep(seconds)
    return robot.loop_report()


def row(name: str, r: dict[str, Any]) -> str:
    p, c = r["period_ms"], r["compute_ms"]
    return (
        f"| {name} | {r['cycles']} | {p['p50']:.3f} / {p['p99']:.3f} / {p['max']:.2f} | "
        f"{c['p50']:.3f} / {c['p99']:.3f} / {c['max']:.2f} | {r['late']} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--franka-sim", action="store_true", help="also against the server")
    args = parser.parse_args()
    print(f"machine: {platform.node()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
    print("| plant, tree thread | cycles | period p50/p99/max ms | compute p50/p99/max ms | late |")
    print("|---|---|---|---|---|")
    sim = SimRobot(seed=0)
    robot = standin_robot(sim, MEASURE, realtime=True)
    capture = robot._cameras["wrist"]
    try:
        for busy in (False, True):
            r = measure(robot, args.seconds, busy, capture)
            print(row(f"stand-in, {'busy' if busy else 'idle'}", r), flush=True)
    finally:
        robot.close()
        sim.close()
    if args.franka_sim:
        import pylibfranka as franka
        from franka_sim import running_franka_sim

        with running_franka_sim(Path(tempfile.mkdtemp())) as server:
            arm = franka.Robot(server.host, franka.RealtimeConfig.kIgnore)
            hand = franka.Gripper(server.host)
            robot = FR3Robot(arm, hand, franka.Torques, config=MEASURE).start()
            render = SimRobot(seed=0)  # the tree's camera work, on a cell of its own
            try:
                for busy in (False, True):
                    r = measure(robot, args.seconds, busy, lambda: render.capture("wrist"))
                    print(row(f"franka-sim, {'busy' if busy else 'idle'}", r), flush=True)
            finally:
                robot.close()
                render.close()
    print(f"load at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
