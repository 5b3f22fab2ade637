"""A real SIGKILL of a collecting `crux collect` process, then `--resume`: the dataset opens
with every completed episode intact after the kill, and the resumed run (two workers)
reaches N without rerunning or altering the completed episodes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from project import ROOT

from skills.learning.dataset import load

ENV = {**os.environ, "MUJOCO_GL": "egl"}
TREE = "trees/lego_stack_collect.yaml"
N = 6


def crux(*args: str) -> list[str]:
    return [sys.executable, "-c", "from crux.cli import app; app()", *args]


def committed(out: Path) -> int:
    try:
        return json.loads((out / "data" / "metadata.json").read_text())["total_episodes"]
    except (FileNotFoundError, json.JSONDecodeError):
        return 0


def test_sigkill_then_resume_reaches_n(tmp_path: Path) -> None:
    out = tmp_path / "crux" / "lego-v0"  # a folder named by its Minari id
    args = [TREE, "--episodes", str(N), "--out", str(out), "-p", "p=0.3", "-p", "max_steps=40"]
    proc = subprocess.Popen(
        crux("collect", *args), cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE, start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while committed(out) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
    time.sleep(0.4)  # into the next episode: the kill lands mid-episode
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL

    survived = load(out)
    k = survived.total_episodes
    assert 2 <= k < N
    before = list(survived.iterate_episodes())
    for ep in before:
        t = len(ep.actions)
        assert t >= 1 and t <= 40 and len(ep.observations["wrist"]) == t + 1
        assert ep.terminations[-1] or ep.truncations[-1]
    seeds = [m["seed"] for m in survived.storage.get_episode_metadata(range(k))]

    again = subprocess.run(crux("collect", *args), cwd=ROOT, env=ENV, capture_output=True,
                           text=True, timeout=120)  # fmt: skip
    assert again.returncode == 2 and "--resume" in again.stderr  # no silent overwrite

    resumed = subprocess.run(crux("collect", *args, "--resume", "--workers", "2"), cwd=ROOT,
                             env=ENV, capture_output=True, text=True, timeout=170)  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr
    assert f"episodes {N}/{N}" in resumed.stdout
    final = load(out)
    assert final.total_episodes == N
    assert final.total_steps == sum(len(ep.actions) for ep in final.iterate_episodes())
    all_seeds = [m["seed"] for m in final.storage.get_episode_metadata(range(N))]
    assert all_seeds[:k] == seeds and len(set(all_seeds)) == N
    for old, new in zip(before, final.iterate_episodes(), strict=False):
        np.testing.assert_array_equal(old.actions, new.actions)
        np.testing.assert_array_equal(old.observations["wrist"], new.observations["wrist"])
