"""`crux eval --ray` and `crux collect --ray` (crux/workers.py) on a real local Ray cluster
with token authentication (tests/support/ray_cluster.py): the same seeds give the same rows and the
same episodes as local runs, `--resume` extends a run the same way, progress is printed as
trials and episodes finish, and a client without the token is refused with exit 2."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from project import ROOT
from ray_cluster import AUTH_VARS, ray_cluster

from skills.learning.dataset import load

pytestmark = pytest.mark.xdist_group("ray")  # one Ray cluster at a time (conftest.py)

EVAL = ["eval", "trees/lego_stack_mppe.yaml", "--task", "lego_stack", "--seed", "3",
        "--noise", "4,2", "--max-ticks", "240"]  # fmt: skip
COLLECT = ["collect", "trees/lego_stack_collect.yaml", "-p", "p=0.3", "-p", "max_steps=20",
           "--seed", "7"]  # fmt: skip
TIMING = {"wall_s", "cycle_time_s"}  # what may differ between two runs of one seed


def crux(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "crux", *args], cwd=ROOT, capture_output=True, text=True,
        timeout=400, check=False, env={**(env or os.environ), "MUJOCO_GL": "egl"},
    )  # fmt: skip


def rows(run: Path) -> list[dict[str, Any]]:
    doc = json.loads((run / "results.json").read_text())
    return [{k: v for k, v in row.items() if k not in TIMING} for row in doc["rows"]]


def episodes(folder: Path) -> dict[int, Any]:
    """The dataset's episodes by seed (workers may finish them in either order)."""
    data = load(folder)
    meta = data.storage.get_episode_metadata(range(data.total_episodes))
    return {m["seed"]: ep for m, ep in zip(meta, data.iterate_episodes(), strict=True)}


@pytest.fixture(scope="module")
def address() -> Iterator[str]:
    with ray_cluster(cpus=2) as head:
        yield head


def test_eval_on_ray_gives_the_local_rows_and_resumes_the_same(
    address: str, tmp_path: Path
) -> None:
    local = crux(*EVAL, "--trials", "3", "--out", str(tmp_path / "local"))
    assert local.returncode in (0, 1), local.stderr[-2000:]
    first = crux(*EVAL, "--trials", "2", "--ray", address, "--out", str(tmp_path / "ray"))
    assert first.returncode in (0, 1), first.stderr[-2000:]
    assert "2/2" in first.stdout + first.stderr  # the progress bar counted both trials
    assert rows(tmp_path / "ray") == rows(tmp_path / "local")[:2]
    more = crux(*EVAL, "--trials", "3", "--ray", address, "--out", str(tmp_path / "ray"),
                "--resume")  # fmt: skip
    assert more.returncode in (0, 1), more.stderr[-2000:]
    doc = json.loads((tmp_path / "ray" / "results.json").read_text())
    assert doc["timing"]["resumed"] == 2  # only the third trial ran again
    assert rows(tmp_path / "ray") == rows(tmp_path / "local")


def test_collect_on_ray_records_the_local_episodes(address: str, tmp_path: Path) -> None:
    local, ray = tmp_path / "crux" / "local-v0", tmp_path / "crux" / "ray-v0"  # Minari ids
    done = crux(*COLLECT, "--episodes", "2", "--out", str(local))
    assert done.returncode == 0, done.stderr[-2000:]
    remote = crux(*COLLECT, "--episodes", "2", "--out", str(ray), "--ray", address)
    assert remote.returncode == 0, remote.stderr[-2000:]
    assert "episodes 2/2" in remote.stdout
    a, b = episodes(local), episodes(ray)
    assert sorted(a) == sorted(b) == [7, 8]
    for seed, ep in a.items():
        np.testing.assert_array_equal(ep.actions, b[seed].actions)
        np.testing.assert_array_equal(ep.observations["wrist"], b[seed].observations["wrist"])


def test_a_client_without_the_token_is_refused_with_exit_2(address: str, tmp_path: Path) -> None:
    bare = {k: v for k, v in os.environ.items() if k not in AUTH_VARS}
    bare["HOME"] = str(tmp_path)  # and no ~/.ray/auth_token to fall back on
    done = crux(*EVAL, "--trials", "1", "--ray", address, "--out", str(tmp_path / "r"), env=bare)
    assert done.returncode == 2, done.stderr[-2000:]
    assert "refused this client" in done.stderr and "Traceback" not in done.stderr
