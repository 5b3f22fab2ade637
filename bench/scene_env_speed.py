"""Speed of the scenes on the full cell: scripted episodes and the critical-segment envs.

Run: MUJOCO_GL=egl .venv/bin/python bench/scene_env_speed.py
Prints, per scene: wall time and real-time factor of a whole scripted pick-transport-insert
episode, the env's reset time (scripted pick and transport to the segment start), and env
steps/s with the 224 x 224 wrist image rendered every step. Numbers go to bench/RESULTS.md.
"""

from __future__ import annotations

import os
import platform
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from sim.envs import InsertEnv  # noqa: E402
from sim.scenes import make_scene  # noqa: E402
from sim.scripted import ScriptedInsertion  # noqa: E402
from sim.sim_robot import SimRobot  # noqa: E402

SEEDS = range(5)
ENV_STEPS = 150


def scripted(scene_name: str) -> tuple[float, float, int]:
    """Mean wall s per episode, real-time factor, successes."""
    robot = SimRobot(make_scene(scene_name), seed=0)
    wall = sim = 0.0
    ok = 0
    for seed in SEEDS:
        robot.reset(seed)
        t0, s0 = time.perf_counter(), robot.state().time
        ok += ScriptedInsertion(robot, robot.ground_truth).run().success
        wall += time.perf_counter() - t0
        sim += robot.state().time - s0
    robot.close()
    return wall / len(SEEDS), sim / wall, ok


def env_speed(scene_name: str) -> tuple[float, float]:
    """Mean reset wall s, env steps per wall second (zero action, wrist image each step)."""
    env = InsertEnv(scene_name)
    resets = []
    steps = 0
    t_steps = 0.0
    for seed in SEEDS:
        t0 = time.perf_counter()
        env.reset(seed=seed)
        resets.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in range(ENV_STEPS):
            _, _, terminated, truncated, _ = env.step(np.zeros(4, np.float32))
            steps += 1
            if terminated or truncated:
                break
        t_steps += time.perf_counter() - t0
    env.close()
    return float(np.mean(resets)), steps / t_steps


def main() -> None:
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    for name in ("lego_stack", "peg_in_hole"):
        wall, rtf, ok = scripted(name)
        reset, sps = env_speed(name)
        print(
            f"{name}: scripted episode {wall:.2f} s wall ({rtf:.0f}x real time, "
            f"{ok}/{len(SEEDS)} success); env reset {reset:.2f} s; env {sps:.0f} steps/s "
            f"({sps / 15:.1f}x the 15 Hz policy rate)"
        )


if __name__ == "__main__":
    main()
