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
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    with pytest.raises(TypeError):  # Minari takes every folder for an id: migrate first (docs)
        minari.list_local_datasets()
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


def test_lerobot_export_has_the_v3_layout_and_the_data(collected: Path, tmp_path: Path) -> None:
    # lerobot does not install beside this torch (0.4's v3.0 needs torch < 2.11): the layout
    # is checked with pyarrow against LeRobot's documented one (docs/collection.md, "Export")
    import imageio.v3 as iio
    import pyarrow.parquet as pq

    source, out = collected / "crux" / "lego-v0", tmp_path / "lego_lerobot"
    done = CliRunner().invoke(app, ["data", "export", str(source), "--out", str(out)])
    assert done.exit_code == 0, done.output
    assert f"{out}: LeRobotDataset v3.0, 1 episodes, {STEPS} frames at 15 fps" in done.output
    info = json.loads((out / "meta" / "info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["total_frames"] == STEPS
    features = info["features"]
    wrist = features["observation.images.wrist"]
    assert wrist["dtype"] == "video" and wrist["shape"] == [64, 64, 3]
    episode = next(minari.MinariDataset(source / "data").iterate_episodes())
    frames = pq.read_table(out / info["data_path"].format(chunk_index=0, file_index=0))
    assert set(frames.column_names) == set(features) - {"observation.images.wrist"}
    assert frames.num_rows == STEPS and frames["index"].to_pylist() == list(range(STEPS))
    np.testing.assert_array_equal(np.stack(frames["action"].to_numpy(zero_copy_only=False)),
                                  episode.actions)  # fmt: skip
    state = np.stack(frames["observation.state"].to_numpy(zero_copy_only=False))
    names = features["observation.state"]["names"]
    assert len(names) == state.shape[1] == 22 and names[2] == "ft.fz"
    np.testing.assert_array_equal(state[:, 2], episode.observations["ft"][:STEPS, 2])
    assert frames["next.done"].to_pylist() == [False] * (STEPS - 1) + [True]
    episodes = pq.read_table(out / "meta" / "episodes" / "chunk-000" / "file-000.parquet")
    row = episodes.to_pylist()[0]
    assert (row["length"], row["dataset_from_index"], row["dataset_to_index"]) == (STEPS, 0, STEPS)
    assert row["videos/observation.images.wrist/to_timestamp"] == pytest.approx(STEPS / 15)
    tasks = pq.read_table(out / "meta" / "tasks.parquet")
    assert tasks["task_index"].to_pylist() == [0] and row["tasks"] == tasks["task"].to_pylist()
    assert json.loads(tasks.schema.metadata[b"pandas"])["index_columns"] == ["task"]
    stats = json.loads((out / "meta" / "stats.json").read_text())
    assert np.allclose(stats["action"]["min"], episode.actions.min(axis=0))
    assert np.array(stats["observation.images.wrist"]["mean"]).shape == (3, 1, 1)
    video = out / info["video_path"].format(
        video_key="observation.images.wrist", chunk_index=0, file_index=0
    )
    decoded = iio.imread(video)  # imageio-ffmpeg, from the lock
    assert decoded.shape == (STEPS, 64, 64, 3)
    error = np.abs(decoded.astype(float) - episode.observations["wrist"][:STEPS]).mean()
    assert error < 10.0, error  # H.264 of the lossless crops: close, not equal
    again = CliRunner().invoke(app, ["data", "export", str(source), "--out", str(out)])
    assert again.exit_code == 2 and "already exists" in again.output
