"""The dataset writer: Minari reads back exactly what was written, and a crash mid-commit
(a half-written shard, a stale link file) leaves the dataset readable with every committed
episode; reopening drops the half-written one."""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import minari
import numpy as np
import pytest
from typer.testing import CliRunner

from crux.cli import app
from skills.learning.dataset import (
    DatasetFileError,
    DatasetWriter,
    Episode,
    episode_attrs,
    load,
    merge,
    observation_space,
    wrist_crop,
)

CROP = 16


def episode(steps: int, seed: int, success: bool) -> Episode:
    rng = np.random.default_rng(seed)
    t1 = steps + 1
    obs = {
        "wrist": rng.integers(0, 256, (t1, CROP, CROP, 3), dtype=np.uint8),
        "ft": rng.normal(size=(t1, 6)).astype(np.float32),
        "ctrl_error": rng.uniform(-0.01, 0.01, (t1, 6)).astype(np.float32),
        "ee_velocity": rng.normal(0, 0.01, (t1, 6)).astype(np.float32),
        "prev_action": rng.uniform(-1, 1, (t1, 4)).astype(np.float32),
    }
    terms = np.zeros(steps, bool)
    terms[-1] = success
    return Episode(
        observations=obs,
        actions=rng.uniform(-1, 1, (steps, 4)).astype(np.float32),
        rewards=np.where(terms, 10.0, 0.0),
        terminations=terms,
        truncations=~terms & (np.arange(steps) == steps - 1),
        infos={
            "tcp_rel_safe": rng.uniform(-0.02, 0.02, (t1, 3)).astype(np.float32),
            "in_contact": rng.random(t1) < 0.5,
        },
        attrs={"seed": seed, "success": success, "safe_radius": 0.02, "wall_s": 1.5},
    )


def assert_same(read: minari.EpisodeData, written: Episode) -> None:
    for key, value in written.observations.items():
        np.testing.assert_array_equal(read.observations[key], value)  # lossless, also images
    np.testing.assert_array_equal(read.actions, written.actions)
    np.testing.assert_array_equal(read.rewards, written.rewards)
    np.testing.assert_array_equal(read.terminations, written.terminations)
    np.testing.assert_array_equal(read.truncations, written.truncations)
    for key, value in written.infos.items():
        np.testing.assert_array_equal(read.infos[key], value)


def test_round_trip_through_minari(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    root = tmp_path / "lego_demo"
    writer = DatasetWriter.create(root, CROP, "crux/lego_demo-v0")
    written = [episode(12, 1, True), episode(30, 2, False), episode(7, 3, True)]
    for ep in written:
        writer.append(ep)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    monkeypatch.chdir("/")  # the shard links resolve relative to the dataset, not the cwd
    dataset = minari.load_dataset("lego_demo")
    assert dataset.total_episodes == 3 and dataset.total_steps == 49
    assert dataset.observation_space == observation_space(CROP)
    for read, ep in zip(dataset.iterate_episodes(), written, strict=True):
        assert_same(read, ep)
    assert [m["seed"] for m in dataset.storage.get_episode_metadata(range(3))] == [1, 2, 3]
    batch = dataset.sample_episodes(2)
    assert len(batch) == 2 and all(b.observations["wrist"].dtype == np.uint8 for b in batch)


def test_a_crash_mid_commit_keeps_every_committed_episode(tmp_path: Path) -> None:
    root = tmp_path / "ds"
    writer = DatasetWriter.create(root, CROP, "crux/ds-v0")
    first, second = episode(10, 1, True), episode(20, 2, False)
    writer.append(first)
    writer.append(second)
    data = root / "data"
    before = (data / "main_data.hdf5").read_bytes(), (data / "metadata.json").read_text()
    # Crash 1: killed while writing the third shard (a truncated .tmp beside the shards).
    (data / "episodes" / "000002.hdf5.tmp").write_bytes(b"\x89HDF\r\n partial")
    # Crash 2 (worse): the third shard was renamed into place, the link file not yet updated.
    writer.append(episode(5, 3, True))
    (data / "main_data.hdf5").write_bytes(before[0])
    (data / "metadata.json").write_text(before[1])
    stale = load(root)  # what a reader sees right after such a crash: the two committed
    assert stale.total_episodes == 2
    assert_same(stale[1], second)
    reopened = DatasetWriter.open(root)  # what --resume does: rebuild from the shards
    assert reopened.total_episodes == 3 and not list(data.rglob("*.tmp"))
    reopened.append(episode(8, 4, False))
    dataset = load(root)
    assert dataset.total_episodes == 4 and dataset.total_steps == 10 + 20 + 5 + 8
    assert_same(dataset[0], first)
    assert json.loads((data / "metadata.json").read_text())["total_episodes"] == 4


def test_create_refuses_an_existing_dataset(tmp_path: Path) -> None:
    DatasetWriter.create(tmp_path / "ds", CROP, "crux/ds-v0")
    with pytest.raises(FileExistsError):
        DatasetWriter.create(tmp_path / "ds", CROP, "crux/ds-v0")


def test_data_info_and_plot(tmp_path: Path) -> None:
    root = tmp_path / "ds"
    writer = DatasetWriter.create(root, CROP, "crux/ds-v0")
    for k, (steps, ok) in enumerate([(12, True), (150, False), (40, True), (150, False)]):
        writer.append(episode(steps, k, ok))
    cli = CliRunner()
    info = cli.invoke(app, ["data", "info", str(root)])
    assert info.exit_code == 0, info.output
    row = next(line for line in info.output.splitlines() if "50%" in line)
    cells = [c.strip() for c in row.strip("│ ").split("│")]
    assert cells[:5] == ["4", "2 (50%)", "2", "352", "88.0"]
    _, attrs = episode_attrs(root)
    assert [a["seed"] for a in attrs] == [0, 1, 2, 3]
    png = tmp_path / "plot.png"
    shown = cli.invoke(app, ["data", "plot", str(root), "--out", str(png)])
    assert shown.exit_code == 0, shown.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and os.path.getsize(png) > 10_000
    with h5py.File(root / "data" / "main_data.hdf5") as f:  # links, not copies
        assert isinstance(f.get("episode_0", getlink=True), h5py.ExternalLink)


def test_merge_keeps_every_episode_in_order_and_the_sources_unchanged(tmp_path: Path) -> None:
    a = DatasetWriter.create(tmp_path / "a", CROP, "crux/a-v0", {"task": "t", "params": {"p": 0.6}})
    b = DatasetWriter.create(tmp_path / "b", CROP, "crux/b-v0", {"task": "t", "params": {"p": 0.8}})
    first = [episode(5, 1, True), episode(9, 2, False)]
    second = [episode(4, 3, False)]
    for ep in first:
        a.append(ep)
    for ep in second:
        b.append(ep)
    result = CliRunner().invoke(
        app,
        ["data", "merge", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "ab")],
    )
    assert result.exit_code == 0, result.output
    assert "3 episodes, 18 datapoints" in result.output
    merged = load(tmp_path / "crux" / "ab-v0")  # --out ab: the folder of its id, crux/ab-v0
    assert merged.total_episodes == 3 and merged.id == "crux/ab-v0"
    for read, ep in zip(merged.iterate_episodes(), first + second, strict=True):
        assert_same(read, ep)
    metadata, attrs = episode_attrs(tmp_path / "crux" / "ab-v0")
    assert [x["id"] for x in attrs] == [0, 1, 2] and [x["seed"] for x in attrs] == [1, 2, 3]
    assert metadata["params"] == {}  # they differ: each source's are kept in merged_from
    assert [m["params"] for m in metadata["merged_from"]] == [{"p": 0.6}, {"p": 0.8}]
    assert [x["id"] for x in episode_attrs(tmp_path / "b")[1]] == [0]  # not renumbered in place
    assert not (tmp_path / "crux" / "ab-v0.tmp").exists()


def test_merge_refuses_other_tasks_and_an_existing_output(tmp_path: Path) -> None:
    DatasetWriter.create(tmp_path / "a", CROP, "crux/a-v0", {"task": "lego"}).append(
        episode(3, 1, True)
    )
    DatasetWriter.create(tmp_path / "b", CROP, "crux/b-v0", {"task": "peg"}).append(
        episode(3, 2, True)
    )
    runner = CliRunner()
    result = runner.invoke(
        app,
        ["data", "merge", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "ab")],
    )
    assert result.exit_code == 2
    assert "metadata.json: its task differs" in result.output and not (tmp_path / "ab").exists()
    result = runner.invoke(
        app,
        ["data", "merge", str(tmp_path / "a"), str(tmp_path / "a"), "--out", str(tmp_path / "b")],
    )
    assert result.exit_code == 2 and "already exists" in result.output
    assert episode_attrs(tmp_path / "b")[0]["task"] == "peg"  # untouched


def test_wrist_crop_is_the_one_the_episodes_were_recorded_with(tmp_path: Path) -> None:
    # A policy must see the crop it was trained on: the dataset says which. Episodes from
    # before the radius was stored were cropped to the safe sphere (safe_radius).
    old = DatasetWriter.create(tmp_path / "old", CROP, "crux/old-v0")
    old.append(episode(3, 1, True))
    assert wrist_crop(tmp_path / "old") == {"px": CROP, "radius": 0.02}
    wide = episode(3, 2, True)
    wide.attrs["crop_radius"] = 0.05
    new = DatasetWriter.create(tmp_path / "new", CROP, "crux/new-v0")
    new.append(wide)
    assert wrist_crop(tmp_path / "new") == {"px": CROP, "radius": 0.05}
    with pytest.raises(ValueError, match="its wrist crop .* differs"):
        merge([tmp_path / "old", tmp_path / "new"], tmp_path / "both")
    assert not (tmp_path / "both").exists() and not (tmp_path / "both.tmp").exists()
    old.append(wide)  # one of each: no single crop to deploy with
    with pytest.raises(DatasetFileError, match=r"radius \[0.02, 0.05\] m"):
        wrist_crop(tmp_path / "old")
