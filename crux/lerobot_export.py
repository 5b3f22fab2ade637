"""A Crux dataset in the LeRobotDataset v3.0 layout (`crux data export --format lerobot`).

The layout is LeRobot's (its `datasets/utils.py` path templates, `lerobot` 0.4): one parquet
of frames (`data/chunk-000/file-000.parquet`), the wrist crops as one H.264 video with every
episode in turn (`videos/observation.images.wrist/chunk-000/file-000.mp4`), and `meta/`:
`info.json` (features, fps, path templates), `stats.json` (min, max, mean, std, count per
feature; images per channel in [0, 1]), `tasks.parquet` (task string -> task_index, the
string as pandas' index) and `episodes/chunk-000/file-000.parquet` (each episode's length,
its frames' rows, its video's time range, its seed and success).

A frame is LeRobot's step: the observation at t, the action taken, and `next.reward`,
`next.done`, `next.success` of that transition; an episode of T steps is T frames (Minari's
last observation, after the last action, has no frame). `observation.state` is the
low-dimensional observation in the order its `names` give (F/T, controller error, TCP twist,
previous action). The video is lossy, as LeRobot's are; the Crux dataset stays the lossless
source. One file of each kind: a dataset holds far less than LeRobot's 100 MB per data file.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

import imageio_ffmpeg
import numpy as np
from numpy.typing import NDArray

from skills.learning.dataset import episode_attrs, load

CODEBASE_VERSION = "v3.0"
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
VIDEO_PATH = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
TASKS_PATH = "meta/tasks.parquet"
WRIST = "observation.images.wrist"
STATE_PARTS = {  # observation key -> names of its columns in observation.state
    "ft": ["fx", "fy", "fz", "tx", "ty", "tz"],
    "ctrl_error": ["x", "y", "z", "rx", "ry", "rz"],
    "ee_velocity": ["vx", "vy", "vz", "wx", "wy", "wz"],
    "prev_action": ["x", "y", "z", "yaw"],
}
ACTION_NAMES = ["x", "y", "z", "yaw"]
CODEC = {"video.codec": "h264", "video.pix_fmt": "yuv420p"}


def _stats(values: NDArray, image: bool = False) -> dict[str, list[Any]]:
    """LeRobot's per-feature statistics; images (N, H, W, C) per channel, scaled to [0, 1]."""
    x = values.astype(np.float64)
    if image:
        x = x.reshape(-1, x.shape[-1]) / 255.0
    elif x.ndim == 1:
        x = x[:, None]
    out = {k: f(x, axis=0) for k, f in (("min", np.min), ("max", np.max), ("mean", np.mean),
                                         ("std", np.std))}  # fmt: skip
    if image:  # (C,) -> (C, 1, 1), as LeRobot keeps image stats
        out = {k: v[:, None, None] for k, v in out.items()}
    return {**{k: v.tolist() for k, v in out.items()}, "count": [int(len(values))]}


def _encode(frames: NDArray, fps: int, path: Path) -> None:
    """RGB frames (N, H, W, 3) uint8 -> an H.264 mp4 (ffmpeg from imageio-ffmpeg's wheel)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    h, w = frames.shape[1:3]
    command = [
        imageio_ffmpeg.get_ffmpeg_exe(), "-loglevel", "error", "-y", "-f", "rawvideo",
        "-pix_fmt", "rgb24", "-s", f"{w}x{h}", "-r", str(fps), "-i", "-", "-c:v", "libx264",
        "-pix_fmt", "yuv420p", "-g", "2", "-crf", "18", str(path),
    ]  # fmt: skip
    done = subprocess.run(command, input=np.ascontiguousarray(frames).tobytes(),
                          capture_output=True, check=False)  # fmt: skip
    if done.returncode != 0:
        raise RuntimeError(f"ffmpeg could not write {path}: {done.stderr.decode()[-500:]}")


def _tasks_table(task: str) -> Any:
    """tasks.parquet as pandas writes it: the task string is the index (LeRobot looks tasks
    up with `tasks.loc[task]`), task_index the one column."""
    import pyarrow as pa

    pandas = {
        "index_columns": ["task"],
        "column_indexes": [],
        "columns": [
            {
                "name": "task_index",
                "field_name": "task_index",
                "pandas_type": "int64",
                "numpy_type": "int64",
                "metadata": None,
            },
            {
                "name": "task",
                "field_name": "task",
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": None,
            },
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
    }
    table = pa.table({"task_index": pa.array([0], pa.int64()), "task": pa.array([task])})
    return table.replace_schema_metadata({"pandas": json.dumps(pandas)})


def export_lerobot(root: Path, out: Path) -> dict[str, Any]:
    """Write the dataset at `root` to `out` (which must not exist) in the LeRobotDataset v3.0
    layout; returns its info.json. Built in `out`.tmp, renamed when complete."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out)
    if out.exists():
        raise FileExistsError(f"{out}: already exists; export into a new folder")
    metadata, attrs = episode_attrs(root)
    dataset = load(root)
    periods = {float(a["action_period"]) for a in attrs if a.get("action_period")}
    fps = round(1.0 / periods.pop()) if len(periods) == 1 else 15  # else the robot's 15 Hz
    task = f"{metadata.get('task', 'crux')}: insert over the critical segment"
    tmp = out.with_name(out.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)  # left by an export that crashed
    keys = ("state", "action", "reward", "done", "success", "frame", "episode")
    columns: dict[str, list[NDArray]] = {key: [] for key in keys}
    frames: list[NDArray] = []
    rows: list[dict[str, Any]] = []
    start = 0
    for k, (episode, extra) in enumerate(zip(dataset.iterate_episodes(), attrs, strict=True)):
        n = len(episode.actions)
        obs = episode.observations
        columns["state"].append(np.concatenate([obs[key][:n] for key in STATE_PARTS], axis=1))
        columns["action"].append(episode.actions.astype(np.float32))
        columns["reward"].append(episode.rewards.astype(np.float32))
        ended = np.zeros(n, bool)
        ended[-1] = True
        columns["done"].append(ended)
        columns["success"].append(episode.terminations.astype(bool))
        columns["frame"].append(np.arange(n))
        columns["episode"].append(np.full(n, k))
        frames.append(obs["wrist"][:n])
        video = f"videos/{WRIST}"
        rows.append({
            "episode_index": k, "tasks": [task], "length": n,
            "data/chunk_index": 0, "data/file_index": 0,
            "dataset_from_index": start, "dataset_to_index": start + n,
            f"{video}/chunk_index": 0, f"{video}/file_index": 0,
            f"{video}/from_timestamp": start / fps, f"{video}/to_timestamp": (start + n) / fps,
            "meta/episodes/chunk_index": 0, "meta/episodes/file_index": 0,
            "seed": int(extra.get("seed", -1)), "success": bool(extra.get("success")),
        })  # fmt: skip
        start += n
    data = {key: np.concatenate(v) if v else np.zeros(0) for key, v in columns.items()}
    total = start
    state_names = [f"{key}.{name}" for key, names in STATE_PARTS.items() for name in names]
    arrays = {
        "observation.state": data["state"].astype(np.float32).reshape(total, len(state_names)),
        "action": data["action"].reshape(total, len(ACTION_NAMES)),
        "next.reward": data["reward"],
        "next.done": data["done"].astype(bool),
        "next.success": data["success"].astype(bool),
        "timestamp": (data["frame"] / fps).astype(np.float32),
        "frame_index": data["frame"].astype(np.int64),
        "episode_index": data["episode"].astype(np.int64),
        "index": np.arange(total, dtype=np.int64),
        "task_index": np.zeros(total, np.int64),
    }
    table = pa.table({
        key: pa.FixedSizeListArray.from_arrays(pa.array(v.reshape(-1)), v.shape[1])
        if v.ndim == 2 else pa.array(v)
        for key, v in arrays.items()
    })  # fmt: skip
    path = tmp / DATA_PATH.format(chunk_index=0, file_index=0)
    path.parent.mkdir(parents=True)
    pq.write_table(table, path)
    wrist = np.concatenate(frames) if frames else np.zeros((0, 64, 64, 3), np.uint8)
    h, w = wrist.shape[1:3]
    _encode(wrist, fps, tmp / VIDEO_PATH.format(video_key=WRIST, chunk_index=0, file_index=0))
    meta = tmp / "meta"
    (meta / "episodes" / "chunk-000").mkdir(parents=True)
    stats = {key: _stats(v) for key, v in arrays.items()}
    stats[WRIST] = _stats(wrist, image=True)
    for row, first in zip(rows, [r["dataset_from_index"] for r in rows], strict=True):
        part = slice(first, first + row["length"])
        for key in ("observation.state", "action", "next.reward"):
            for stat, value in _stats(arrays[key][part]).items():
                row[f"stats/{key}/{stat}"] = value
    pq.write_table(pa.Table.from_pylist(rows), tmp / EPISODES_PATH.format(chunk_index=0,
                                                                        file_index=0))  # fmt: skip
    pq.write_table(_tasks_table(task), tmp / TASKS_PATH)
    scalar = {"next.reward": "float32", "next.done": "bool", "next.success": "bool",
              "timestamp": "float32", "frame_index": "int64", "episode_index": "int64",
              "index": "int64", "task_index": "int64"}  # fmt: skip
    features: dict[str, Any] = {
        WRIST: {
            "dtype": "video", "shape": [h, w, 3], "names": ["height", "width", "channels"],
            "info": {"video.height": h, "video.width": w, **CODEC, "video.is_depth_map": False,
                     "video.fps": fps, "video.channels": 3, "has_audio": False},
        },
        "observation.state": {"dtype": "float32", "shape": [len(state_names)],
                              "names": state_names},
        "action": {"dtype": "float32", "shape": [len(ACTION_NAMES)], "names": ACTION_NAMES},
        **{key: {"dtype": dtype, "shape": [1], "names": None} for key, dtype in scalar.items()},
    }  # fmt: skip
    info = {
        "codebase_version": CODEBASE_VERSION,
        "robot_type": "franka_fr3",
        "total_episodes": len(rows),
        "total_frames": total,
        "total_tasks": 1,
        "chunks_size": 1000,
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": fps,
        "splits": {"train": f"0:{len(rows)}"},
        "data_path": DATA_PATH,
        "video_path": VIDEO_PATH,
        "features": features,
    }
    (meta / "info.json").write_text(json.dumps(info, indent=4))
    (meta / "stats.json").write_text(json.dumps(stats, indent=4))
    os.replace(tmp, out)
    return info
