"""Minari-compatible HDF5 datasets written one episode at a time, crash-safe.

Layout (a Minari dataset directory, loadable with `minari.load_dataset(ID)` where the data
root is MINARI_DATASETS_PATH, or `minari.MinariDataset(path / "data")`):

    ROOT/crux/NAME-v0/data/metadata.json      Minari metadata (spaces, counts, dataset_id,
                                              dataset_size, env_spec) + collection
    ROOT/crux/NAME-v0/data/main_data.hdf5     groups `episode_<k>`: HDF5 external links
    ROOT/crux/NAME-v0/data/episodes/<k>.hdf5  one complete episode per file (the truth)

The folder's path below the root is the dataset's id (`crux/NAME-v0`), as Minari finds it.
Datasets of the earlier layout (`ROOT/NAME`, id `crux/NAME-v0` all the same) still read:
`locate` finds either, and `crux data migrate` moves one to its id's folder.

Why shards: HDF5 is not crash-safe; a SIGKILL while a group is being written can leave the
whole file unreadable. Each episode is written to `<k>.hdf5.tmp`, fsync'd and renamed (atomic on
POSIX), then the small link file and metadata.json are rewritten the same way. A crash at any
point leaves either the previous or the new consistent state; `DatasetWriter.open` rebuilds the
link file and the counts from the shards, so a resumed run continues from every completed
episode. Images are stored raw (`jpeg_encoding: false`, lossless), Gymnasium conventions: T+1
observations and infos, T actions, rewards, terminations, truncations.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import h5py
import minari
import numpy as np
from minari.serialization import serialize_space
from numpy.typing import NDArray

SHARDS = "episodes"
MAIN_FILE = "main_data.hdf5"
METADATA_FILE = "metadata.json"
FT_LIMIT = 500.0  # N / Nm bound of the F/T observation space


VERSIONED = re.compile(r"[\w.-]+-v\d+")  # a Minari id's last part: NAME-vN


def dataset_id(root: Path | str) -> str:
    """The Minari id of the dataset folder `root`: `NAMESPACE/NAME-vN`, its own path below
    the data root; a folder of the earlier layout (`data/NAME`, or a sweep's `dataset`)
    keeps the id it always had, `crux/NAME-v0`."""
    path = Path(root).resolve()
    if VERSIONED.fullmatch(path.name):
        return f"{path.parent.name}/{path.name}"
    return f"crux/{path.name}-v0"


def data_root() -> Path:
    """Where Minari ids resolve: MINARI_DATASETS_PATH, else the project's `data/`."""
    return Path(os.environ.get("MINARI_DATASETS_PATH") or "data")


def id_folder(path: Path | str) -> Path:
    """The folder a dataset named by `path` lives in: `path` itself when its name is
    NAME-vN, else the id's folder beside it (`data/NAME` -> `data/crux/NAME-v0`)."""
    path = Path(path)
    if VERSIONED.fullmatch(path.name):
        return path
    return path.parent / "crux" / f"{path.name}-v0"


def locate(name: Path | str) -> Path:
    """The dataset folder `name` means: a dataset folder (either layout), a Minari id below
    the data root (`crux/NAME-v0`), or an earlier path whose dataset was migrated
    (`data/NAME`, now `data/crux/NAME-v0`: the paths in policies' sidecars and commands)."""
    path = Path(name)
    root = data_root()
    others: dict[Path, str] = {}  # each place once, only places a dataset could be
    if not path.is_absolute() and not Path(os.path.abspath(path)).is_relative_to(
        os.path.abspath(root)
    ):  # `data/NAME` is a path below the root already, no id `data/NAME` in it
        others[root / path] = "a Minari id"
    others.setdefault(id_folder(path), "a migrated dataset")
    others.pop(path, None)
    for candidate in (path, *others):
        if (candidate / "data" / METADATA_FILE).is_file():
            return candidate
    nor = " or ".join(f"{what} at {place}" for place, what in others.items())
    raise DatasetFileError(
        f"{path / 'data' / METADATA_FILE}: no such file (not a dataset?)"
        + (f", nor {nor}" if nor else "")
    )


class DatasetFileError(RuntimeError):
    """A dataset file is missing, truncated or corrupt; the message names the file and why.

    Committed files are only ever replaced whole (tmp, fsync, rename), so a crash cannot cause
    this: it means the files were damaged afterwards, and guessing would hide lost episodes.
    """


def read_metadata(data: Path) -> dict[str, Any]:
    """metadata.json of the dataset folder `data`, checked for the episode count."""
    path = data / METADATA_FILE
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DatasetFileError(f"{path}: no such file (not a dataset?)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise DatasetFileError(f"{path}: not valid JSON ({err})") from None
    count = value.get("total_episodes") if isinstance(value, dict) else None
    if not isinstance(count, int) or isinstance(count, bool) or count < 0:
        raise DatasetFileError(f"{path}: no valid total_episodes count")
    return value


def _shard_attrs(shard: Path, node: h5py.Group | h5py.File) -> dict[str, Any]:
    """The attributes of one episode, or DatasetFileError when its file is unreadable."""
    try:
        return _plain(dict(node.attrs))
    except (OSError, KeyError) as err:
        raise DatasetFileError(f"{shard}: unreadable episode file ({err})") from None


def observation_space(crop_px: int) -> gym.spaces.Dict:
    """The observation of the critical segment (no absolute pose: the policy is local)."""
    return gym.spaces.Dict(
        {
            "wrist": gym.spaces.Box(0, 255, (crop_px, crop_px, 3), np.uint8),
            "ft": gym.spaces.Box(-FT_LIMIT, FT_LIMIT, (6,), np.float32),
            "ctrl_error": gym.spaces.Box(-1.0, 1.0, (6,), np.float32),
            "ee_velocity": gym.spaces.Box(-10.0, 10.0, (6,), np.float32),
            "prev_action": gym.spaces.Box(-1.0, 1.0, (4,), np.float32),
        }
    )


ACTION_SPACE = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)  # x, y, z, yaw in [-1, 1]


@dataclass
class Episode:
    """One episode in Gymnasium layout; `attrs` are per-episode scalars (seed, ds_grasp...)."""

    observations: dict[str, NDArray]  # each (T+1, ...)
    actions: NDArray  # (T, 4)
    rewards: NDArray  # (T,)
    terminations: NDArray  # (T,) bool
    truncations: NDArray  # (T,) bool
    infos: dict[str, NDArray]  # each (T+1, ...)
    attrs: dict[str, Any] = field(default_factory=dict)

    @property
    def steps(self) -> int:
        return int(len(self.actions))

    @property
    def success(self) -> bool:
        return bool(self.steps and self.terminations[-1])


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _replace(tmp: Path, final: Path) -> None:
    """Make `tmp` durable and move it onto `final` in one atomic step."""
    with open(tmp, "rb+") as f:
        os.fsync(f.fileno())
    os.replace(tmp, final)
    _fsync_dir(final.parent)


def _write_json(path: Path, value: dict[str, Any]) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(value, indent=1))
    _replace(tmp, path)


def _shard_name(k: int) -> str:
    return f"{k:06d}.hdf5"


class DatasetWriter:
    """Appends episodes to a dataset directory; see the module docstring for the guarantees."""

    def __init__(
        self,
        root: Path,
        metadata: dict[str, Any],
        totals: list[dict[str, Any]],
        started: float | None = None,
    ):
        """`started`: time.monotonic() when this session began (collection time counts from)."""
        self.root = Path(root)
        self.data = self.root / "data"
        self.shards = self.data / SHARDS
        self.metadata = metadata
        self.episodes = totals  # per committed episode: attrs (seed, steps, success, wall_s)
        self._session_start = time.monotonic() if started is None else started
        self._time_before = float(metadata.get("collection_time_s", 0.0))

    @classmethod
    def create(
        cls,
        root: Path,
        crop_px: int,
        dataset_id: str,
        extra: dict[str, Any] | None = None,
        started: float | None = None,
    ) -> DatasetWriter:
        """A new, empty dataset at `root`; refuses an existing one (use `open`)."""
        data = Path(root) / "data"
        if (data / METADATA_FILE).exists():
            raise FileExistsError(f"{root} already holds a dataset (resume it instead)")
        (data / SHARDS).mkdir(parents=True, exist_ok=True)
        metadata = {
            "dataset_id": dataset_id,
            "minari_version": minari.__version__,
            "data_format": "hdf5",
            "jpeg_encoding": False,
            "observation_space": serialize_space(observation_space(crop_px)),
            "action_space": serialize_space(ACTION_SPACE),
            "total_episodes": 0,
            "total_steps": 0,
            "collection_time_s": 0.0,
            **(extra or {}),
        }
        writer = cls(Path(root), metadata, [], started)
        writer._publish()
        return writer

    @classmethod
    def open(cls, root: Path, started: float | None = None) -> DatasetWriter:
        """An existing dataset, rebuilt from its shards (drops a half-written `.tmp`)."""
        data = Path(root) / "data"
        metadata = read_metadata(data)
        for tmp in data.rglob("*.tmp"):
            tmp.unlink()
        totals = []
        shards = sorted((data / SHARDS).glob("*.hdf5"))
        for k, shard in enumerate(shards):
            if shard.name != _shard_name(k):
                raise ValueError(f"{shard}: episode shards must be numbered 0..N-1")
            try:
                with h5py.File(shard, "r") as f:
                    totals.append(_shard_attrs(shard, f))
            except OSError as err:
                raise DatasetFileError(f"{shard}: unreadable episode file ({err})") from None
        writer = cls(Path(root), metadata, totals, started)
        writer._publish()
        return writer

    @property
    def total_episodes(self) -> int:
        return len(self.episodes)

    @property
    def total_steps(self) -> int:
        return int(sum(e["total_steps"] for e in self.episodes))

    def append(self, episode: Episode) -> int:
        """Commit one complete episode; returns its id. Durable when this returns."""
        k = self.total_episodes
        final = self.shards / _shard_name(k)
        tmp = final.with_suffix(".hdf5.tmp")
        attrs = {**episode.attrs, "id": k, "total_steps": episode.steps}
        with h5py.File(tmp, "w") as f:
            obs = f.create_group("observations")
            for key, value in episode.observations.items():
                obs.create_dataset(key, data=value, chunks=True)
            f.create_dataset("actions", data=episode.actions.astype(np.float32))
            f.create_dataset("rewards", data=episode.rewards.astype(np.float64))
            f.create_dataset("terminations", data=episode.terminations.astype(bool))
            f.create_dataset("truncations", data=episode.truncations.astype(bool))
            infos = f.create_group("infos")
            for key, value in episode.infos.items():
                infos.create_dataset(key, data=value)
            f.attrs.update(attrs)
        _replace(tmp, final)
        self.episodes.append(_plain(attrs))
        self._publish()
        return k

    def describe(self, fields: dict[str, Any]) -> None:
        """Set metadata keys (Minari's env spec, description...) and publish them."""
        self.metadata.update(fields)
        self._publish()

    def _publish(self) -> None:
        """Rewrite the link file and metadata.json from the committed episodes (atomic)."""
        main = self.data / MAIN_FILE
        tmp = main.with_suffix(".hdf5.tmp")
        with h5py.File(tmp, "w", track_order=True) as f:
            for k in range(self.total_episodes):
                f[f"episode_{k}"] = h5py.ExternalLink(f"{SHARDS}/{_shard_name(k)}", "/")
        _replace(tmp, main)
        now = time.monotonic() - self._session_start
        self.metadata.update(
            total_episodes=self.total_episodes,
            total_steps=self.total_steps,
            dataset_size=dataset_size(self.data),
            collection_time_s=round(self._time_before + now, 3),
        )
        _write_json(self.data / METADATA_FILE, self.metadata)


def dataset_size(data: Path) -> float:
    """MB of the files below `data`, rounded as Minari's `get_size` (its CLI lists it)."""
    size = sum(f.stat().st_size for f in Path(data).rglob("*") if f.is_file())
    return round(size / 1e6, 1)


def _plain(attrs: dict[str, Any]) -> dict[str, Any]:
    """HDF5 attribute values as JSON-able Python values."""
    out: dict[str, Any] = {}
    for key, value in attrs.items():
        out[key] = value.tolist() if isinstance(value, np.ndarray | np.generic) else value
    return out


def merge(
    sources: list[Path], out: Path, progress: Callable[[int, int], None] | None = None
) -> tuple[int, int]:
    """One dataset at `out` holding the episodes of `sources` in order, renumbered.

    For data collected in several runs (more episodes, or a wider estimate error added to a
    first set). The sources must share the task, the observation and action spaces and the
    wrist crop. The
    shards are copied (their `id` attributes rewritten; hard links would change the sources
    too) into `out`.tmp, which becomes `out` only when complete. `progress(done, total)`
    is called after each episode. Returns (episodes, datapoints).
    """
    out = Path(out)
    if out.exists():
        raise FileExistsError(f"{out}: already exists; merge into a new folder")
    metas = [read_metadata(Path(src) / "data") for src in sources]
    first = metas[0]
    for src, meta in zip(sources[1:], metas[1:], strict=True):
        for key in ("task", "observation_space", "action_space"):
            if meta.get(key) != first.get(key):
                raise ValueError(
                    f"{Path(src) / 'data' / METADATA_FILE}: its {key} differs from "
                    f"{sources[0]}'s; only datasets of one task and one observation layout merge"
                )
    crops = [wrist_crop(src) for src in sources]
    for src, crop in zip(sources[1:], crops[1:], strict=True):
        if crop != crops[0]:
            raise ValueError(
                f"{Path(src) / 'data'}: its wrist crop {crop} differs from {sources[0]}'s "
                f"{crops[0]}; a policy is trained on one crop (collect with the same crop_radius)"
            )
    tmp = out.with_name(out.name + ".tmp")
    if tmp.exists():
        shutil.rmtree(tmp)  # left by a merge that crashed: never a finished dataset
    (tmp / "data" / SHARDS).mkdir(parents=True)
    total = sum(m["total_episodes"] for m in metas)
    k = 0
    for src, meta in zip(sources, metas, strict=True):
        for j in range(meta["total_episodes"]):
            shard = Path(src) / "data" / SHARDS / _shard_name(j)
            copy = tmp / "data" / SHARDS / _shard_name(k)
            try:
                shutil.copyfile(shard, copy)
                with h5py.File(copy, "r+") as f:
                    f.attrs["id"] = k
            except OSError as err:
                raise DatasetFileError(f"{shard}: unreadable episode file ({err})") from None
            k += 1
            if progress is not None:
                progress(k, total)
    metadata = {
        **first,
        "dataset_id": dataset_id(out),
        "collection_time_s": float(sum(m.get("collection_time_s", 0.0) for m in metas)),
        "params": first.get("params", {})
        if all(m.get("params") == first.get("params") for m in metas)
        else {},
        "merged_from": [
            {"path": str(src), "episodes": m["total_episodes"], "params": m.get("params", {})}
            for src, m in zip(sources, metas, strict=True)
        ],
    }
    if any(m.get("env_spec") != first.get("env_spec") for m in metas):
        metadata.pop("env_spec", None)  # explored differently (max_steps...): no one env
    _write_json(tmp / "data" / METADATA_FILE, metadata)
    writer = DatasetWriter.open(tmp, started=time.monotonic())  # the link file (relative paths)
    os.replace(tmp, out)
    _fsync_dir(out.parent)
    return writer.total_episodes, writer.total_steps


def load(root: Path | str) -> minari.MinariDataset:
    """The dataset at `root` through Minari's own reader."""
    return minari.MinariDataset(Path(root) / "data")


def episode_attrs(root: Path | str) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """(metadata, per-episode attributes) without reading the step data."""
    data = Path(root) / "data"
    metadata = read_metadata(data)
    attrs = []
    try:
        with h5py.File(data / MAIN_FILE, "r") as f:
            for k in range(metadata["total_episodes"]):
                shard = data / SHARDS / _shard_name(k)
                try:
                    node = f[f"episode_{k}"]
                except (OSError, KeyError) as err:
                    raise DatasetFileError(f"{shard}: unreadable episode file ({err})") from None
                attrs.append(_shard_attrs(shard, node))
    except OSError as err:
        raise DatasetFileError(f"{data / MAIN_FILE}: unreadable link file ({err})") from None
    return metadata, attrs


def wrist_crop(root: Path | str) -> dict[str, Any]:
    """The wrist crop the dataset was recorded with: `px` (side) and `radius` (m about the
    target region; None where the episodes do not say), so that deployment builds the
    observation the policy was trained on. Episodes recorded before the radius was stored
    used the safe-sphere radius."""
    metadata, attrs = episode_attrs(root)
    space = json.loads(metadata["observation_space"])
    px = int(space["subspaces"]["wrist"]["shape"][0])
    radii = {a.get("crop_radius", a.get("safe_radius")) for a in attrs}
    if len(radii) > 1:
        shown = sorted(float(r) if r is not None else float("nan") for r in radii)
        raise DatasetFileError(
            f"{Path(root) / 'data'}: episodes recorded with wrist crops of radius {shown} m; "
            "a policy needs one (collect them apart, or with one crop_radius)"
        )
    radius = radii.pop() if radii else None
    return {"px": px, "radius": None if radius is None else float(radius)}


ACTION_ATTRS = ("period", "translation", "rotation", "insert_force")


def action_scale(root: Path | str) -> dict[str, float | None]:
    """What an action meant when the dataset was recorded: the control `period` (s), the
    critical segment's `translation` (m) and `rotation` (rad) per tick at |a| = 1 and its
    `insert_force` (N), as the episodes recorded them (None where they predate it); the
    policy's sidecar states them so that deployment can refuse other bounds."""
    _, attrs = episode_attrs(root)
    out: dict[str, float | None] = {}
    for key in ACTION_ATTRS:
        values = {a.get(f"action_{key}") for a in attrs}
        if len(values) > 1:
            raise DatasetFileError(
                f"{Path(root) / 'data'}: episodes recorded with action_{key} "
                f"{sorted(float(v) if v is not None else float('nan') for v in values)}; a "
                "policy's actions need one meaning (collect them apart)"
            )
        value = values.pop() if values else None
        out[key] = None if value is None else float(value)
    return out
