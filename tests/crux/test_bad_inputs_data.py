"""Damaged datasets (issue 10): a truncated episode file or a corrupt metadata.json is a
`DatasetFileError` naming the file, and `crux data info` exits 2 with it, never a traceback.

Committed files are only replaced whole (tmp, fsync, rename: docs/collection.md), so damage
to a committed file is not a crash to recover from silently; only `.tmp` files are dropped.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from skills.learning.dataset import (
    DatasetFileError,
    DatasetWriter,
    Episode,
    episode_attrs,
    locate,
)

CRUX = str(Path(sys.executable).parent / "crux")
CROP = 16


def episode(steps: int, seed: int) -> Episode:
    rng = np.random.default_rng(seed)
    t1 = steps + 1
    terms = np.zeros(steps, bool)
    terms[-1] = True
    return Episode(
        observations={
            "wrist": rng.integers(0, 256, (t1, CROP, CROP, 3), dtype=np.uint8),
            "ft": rng.normal(size=(t1, 6)).astype(np.float32),
            "ctrl_error": np.zeros((t1, 6), np.float32),
            "ee_velocity": np.zeros((t1, 6), np.float32),
            "prev_action": np.zeros((t1, 4), np.float32),
        },
        actions=rng.uniform(-1, 1, (steps, 4)).astype(np.float32),
        rewards=np.where(terms, 10.0, 0.0),
        terminations=terms,
        truncations=np.zeros(steps, bool),
        infos={"tcp_rel_safe": np.zeros((t1, 3), np.float32), "in_contact": np.zeros(t1, bool)},
        attrs={"seed": seed, "success": True, "wall_s": 1.0},
    )


@pytest.fixture
def dataset(tmp_path: Path) -> Path:
    root = tmp_path / "ds"
    writer = DatasetWriter.create(root, CROP, "crux/bad-v0")
    for k in range(3):
        writer.append(episode(20, k))
    return root


def data_info(root: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [CRUX, "data", "info", str(root)], capture_output=True, text=True, timeout=60, check=False
    )


def test_a_truncated_episode_file_is_a_clear_error(dataset: Path) -> None:
    shard = sorted((dataset / "data" / "episodes").glob("*.hdf5"))[1]
    good = shard.read_bytes()
    shard.write_bytes(good[: len(good) // 3])
    with pytest.raises(DatasetFileError, match=f"{shard.name}: unreadable episode file"):
        episode_attrs(dataset)
    with pytest.raises(DatasetFileError, match=f"{shard.name}: unreadable episode file"):
        DatasetWriter.open(dataset)  # a resume must not paper over a lost episode
    done = data_info(dataset)
    assert done.returncode == 2, done.stderr
    assert f"error: {shard}: unreadable episode file" in done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (b'{"dataset_id": "crux/bad-v0", "total_ep', "not valid JSON"),
        (b'["a list"]', "no valid total_episodes count"),
        (b'{"total_episodes": -3}', "no valid total_episodes count"),
        (b"\xff\xfe\x00", "not valid JSON"),
    ],
)
def test_a_corrupt_metadata_file_is_a_clear_error(
    dataset: Path, damage: bytes, reason: str
) -> None:
    metadata = dataset / "data" / "metadata.json"
    metadata.write_bytes(damage)
    with pytest.raises(DatasetFileError, match=reason):
        DatasetWriter.open(dataset)
    done = data_info(dataset)
    assert done.returncode == 2, done.stderr
    assert f"error: {metadata}: {reason}" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_missing_dataset_is_a_clear_error(tmp_path: Path) -> None:
    done = data_info(tmp_path / "nothing")
    assert done.returncode == 2, done.stderr
    assert "metadata.json: no such file (not a dataset?)" in done.stderr


@pytest.mark.parametrize(
    ("name", "elsewhere", "there"),
    [  # each place named once, and only places a dataset could be (no data/data/NAME)
        ("data/nosuch", ", nor a migrated dataset at data/crux/nosuch-v0", "data/crux/nosuch-v0"),
        (
            "nosuch",
            ", nor a Minari id at data/nosuch or a migrated dataset at crux/nosuch-v0",
            "crux/nosuch-v0",
        ),
        ("crux/nosuch-v0", ", nor a Minari id at data/crux/nosuch-v0", "data/crux/nosuch-v0"),
        ("data/crux/nosuch-v0", "", "data/crux/nosuch-v0"),
    ],
)
def test_a_missing_dataset_names_the_places_it_could_be(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, name: str, elsewhere: str, there: str
) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MINARI_DATASETS_PATH", raising=False)
    with pytest.raises(DatasetFileError) as err:
        locate(name)
    assert str(err.value) == f"{name}/data/metadata.json: no such file (not a dataset?){elsewhere}"
    DatasetWriter.create(tmp_path / there, CROP, "crux/nosuch-v0")
    assert locate(name) == Path(there)  # the place the message named
