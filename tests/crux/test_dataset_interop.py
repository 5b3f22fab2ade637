"""A collected dataset as other tools read it: Minari's CLI and API by the dataset's id (list,
show, load, recover the env it came from), a dataset of the earlier layout migrated to its
id's folder, and the LeRobotDataset export. One tiny collection (one 10-step episode) serves
every test; Minari runs in its own process, from another folder, as a user would run it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import minari
import numpy as np
import pytest
from project import ROOT
from typer.testing import CliRunner

from crux.cli import app
from skills.learning.dataset import DatasetWriter, Episode, episode_attrs
from skills.learning.replay import dataset_hash

STEPS = 10
MINARI = str(Path(sys.executable).parent / "minari")


@pytest.fixture(scope="module")
def collected(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The data root holding crux/lego-v0, collected by `crux collect --out ROOT/lego`."""
    root = tmp_path_factory.mktemp("data")
    done = subprocess.run(
        [sys.executable, "-c", "from crux.cli import app; app()", "collect",
         "trees/lego_stack_collect.yaml", "--episodes", "1", "--out", str(root / "lego"),
         "-p", "p=0.3", "-p", f"max_steps={STEPS}"],
        cwd=ROOT, env={**os.environ, "MUJOCO_GL": "egl"}, capture_output=True, text=True,
        timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    assert f"dataset crux/lego-v0 at {root / 'crux' / 'lego-v0'}" in done.stdout
    return root


def minari_env(root: Path) -> dict[str, str]:
    return {**os.environ, "MINARI_DATASETS_PATH": str(root), "MUJOCO_GL": "egl"}


def test_minari_cli_lists_and_shows_the_dataset_by_its_id(collected: Path) -> None:
    env = minari_env(collected)
    listed = subprocess.run([MINARI, "list", "local"], cwd="/", env=env, capture_output=True,
                            text=True, timeout=120)  # fmt: skip
    assert listed.returncode == 0, listed.stderr
    assert "crux/lego-v0" in listed.stdout and "Misconfigured" not in listed.stderr
    row = next(line for line in listed.stdout.splitlines() if "crux/lego-v0" in line)
    cells = [cell.strip() for cell in row.split("│")]
    assert cells[2:4] == ["1", str(STEPS)] and cells[4].endswith(" MB")  # its dataset_size
    shown = subprocess.run([MINARI, "show", "crux/lego-v0"], cwd="/", env=env,
                           capture_output=True, text=True, timeout=180)  # fmt: skip
    assert shown.returncode == 0, shown.stderr
    assert "Failed to make env" not in shown.stderr  # minari show builds the env from the spec
    specs = shown.stdout.split("Environment Specs")[1]
    assert "crux/LegoStack-Insert-v0" in specs and "(64, 64, 3)" in specs
    assert "pi_explore (p=0.3)" in shown.stdout and "trees/lego_stack_collect.yaml" in shown.stdout


RECOVER = """
import minari
dataset = minari.load_dataset("crux/lego-v0")
env = dataset.recover_environment()
assert env.observation_space == dataset.observation_space, env.observation_space
assert env.action_space == dataset.action_space
episode = next(dataset.iterate_episodes())
obs, _ = env.reset(seed=0)
assert obs["wrist"].shape == (64, 64, 3)  # the crop the data holds, not 224 x 224
for action in episode.actions:
    obs, reward, terminated, truncated, _ = env.step(action)
    assert dataset.observation_space.contains(obs)
print("ended", terminated or truncated, "steps", env.unwrapped.config.max_steps)
"""


def test_recover_environment_rebuilds_the_env_the_data_came_from(collected: Path) -> None:
    done = subprocess.run([sys.executable, "-c", RECOVER], cwd="/", env=minari_env(collected),
                          capture_output=True, text=True, timeout=180)  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    # the tree's max_steps came along in the segment: the recovered env ends where the data did
    assert f"ended True steps {STEPS}" in done.stdout


def old_episode(seed: int) -> Episode:
    rng = np.random.default_rng(seed)
    t1 = 6
    obs = {
        "wrist": rng.integers(0, 256, (t1, 16, 16, 3), dtype=np.uint8),
        "ft": np.zeros((t1, 6), np.float32),
        "ctrl_error": np.zeros((t1, 6), np.float32),
        "ee_velocity": np.zeros((t1, 6), np.float32),
        "prev_action": np.zeros((t1, 4), np.float32),
    }
    return Episode(
        observations=obs,
        actions=rng.uniform(-1, 1, (5, 4)).astype(np.float32),
        rewards=np.zeros(5),
        terminations=np.zeros(5, bool),
        truncations=np.arange(5) == 4,
        infos={"tcp_rel_safe": np.zeros((t1, 3), np.float32)},
        attrs={"seed": seed, "success": False, "safe_radius": 0.02, "crop_radius": 0.02},
    )


def test_migrate_moves_an_earlier_dataset_to_its_id_and_keeps_its_hash(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    old = tmp_path / "lego_p06"  # the earlier layout: data/NAME, id crux/NAME-v0
    extra = {"tree": "trees/lego_stack_collect.yaml", "task": "lego_stack", "params": {"p": 0.6}}
    writer = DatasetWriter.create(old, 16, "crux/lego_p06-v0", extra)
    for seed in (1, 2):
        writer.append(old_episode(seed))
    sha = dataset_hash(old)  # what a policy's sidecar recorded
    monkeypatch.chdir(ROOT)  # the tree and task paths in metadata.json are the project's
    runner = CliRunner()
    done = runner.invoke(app, ["data", "migrate", str(old)])
    assert done.exit_code == 0, done.output
    new = tmp_path / "crux" / "lego_p06-v0"
    assert f"{old} -> {new}: Minari id crux/lego_p06-v0" in done.output
    assert not old.exists() and dataset_hash(new) == sha  # moved, not rewritten
    metadata, attrs = episode_attrs(new)
    assert [a["seed"] for a in attrs] == [1, 2] and metadata["dataset_size"] >= 0.0
    spec = json.loads(metadata["env_spec"])
    assert spec["id"] == "crux/LegoStack-Insert-v0"
    assert spec["kwargs"]["crop"] == {"px": 16, "radius": 0.02}  # what the data holds
    assert spec["kwargs"]["segment"]["max_steps"] == 150  # the task's, as the tree explores it
    info = runner.invoke(app, ["data", "info", str(old)])  # the old path still names it
    assert info.exit_code == 0 and "crux/lego_p06-v0" in info.output, info.output
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    assert "crux/lego_p06-v0" in minari.list_local_datasets()
    assert minari.load_dataset("crux/lego_p06-v0").total_steps == 10
    again = runner.invoke(app, ["data", "migrate", str(old)])  # idempotent, by the old path
    assert again.exit_code == 0 and f"{new} (in place)" in again.output, again.output
    monkeypatch.chdir("/")
    by_id = runner.invoke(app, ["data", "info", "crux/lego_p06-v0"])  # below the data root
    assert by_id.exit_code == 0 and "crux/lego_p06-v0" in by_id.output, by_id.output
