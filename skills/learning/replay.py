"""A collected dataset as in-memory transition tensors, sampled uniformly for offline RL.

Reads the Minari layout of `skills.learning.dataset` (T+1 observations, T actions, separate
terminations and truncations). Episodes are kept whole on one side of a train / held-out
split, so the held-out ones can score the Q-success check on episodes the critics never saw.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, overload

import h5py
import numpy as np
import torch
from torch import Tensor

from skills.learning.agent import IMAGE_KEY, STATE_KEYS, state_vector
from skills.learning.dataset import MAIN_FILE, SHARDS
from skills.learning.encoder import to_input
from skills.learning.sac import Batch


@overload
def _pick(t: Tensor, index: Tensor) -> Tensor: ...
@overload
def _pick(t: None, index: Tensor) -> None: ...
def _pick(t: Tensor | None, index: Tensor) -> Tensor | None:
    """Rows `index` of a column; an absent column (no images) stays absent."""
    return None if t is None else t[index]


def dataset_hash(root: Path | str) -> str:
    """sha256 over the episode shards in order: which data a policy was trained on."""
    h = hashlib.sha256()
    for shard in sorted((Path(root) / "data" / SHARDS).glob("*.hdf5")):
        h.update(shard.name.encode())
        h.update(shard.read_bytes())
    return h.hexdigest()


@dataclass
class Transitions:
    """Flat transitions; `episode` and `step` locate each one (for plots and splits)."""

    state: Tensor  # (N, S) float32
    next_state: Tensor
    image: Tensor | None  # (N, 3, px, px) uint8, index into `frames`
    next_image: Tensor | None
    action: Tensor  # (N, A)
    reward: Tensor  # (N,)
    terminated: Tensor  # (N,) float32
    truncated: Tensor  # (N,) bool
    episode: Tensor  # (N,) int64
    step: Tensor  # (N,) int64
    success: Tensor  # (N,) bool: the transition's episode ended in success
    goal_offset: Tensor  # (N, 4) TCP - goal (dx, dy, dz, dyaw) at s: a label, never observed

    def __len__(self) -> int:
        return int(self.action.shape[0])

    def select(self, mask: Tensor) -> Transitions:
        picked: dict[str, Any] = {k: _pick(v, mask) for k, v in self.__dict__.items()}
        return Transitions(**picked)

    def batch(self, idx: Tensor) -> Batch:
        return Batch(
            _pick(self.state, idx), _pick(self.image, idx), _pick(self.action, idx),
            _pick(self.reward, idx), _pick(self.next_state, idx), _pick(self.next_image, idx),
            _pick(self.terminated, idx),
        )  # fmt: skip

    def sample(self, size: int, generator: torch.Generator | None = None) -> Batch:
        return self.batch(torch.randint(0, len(self), (size,), generator=generator))


def load_transitions(root: Path | str, image_px: int | None) -> Transitions:
    """Every episode of the dataset at `root`; crops resized to `image_px` (None: no images)."""
    cols: dict[str, list[np.ndarray]] = {}

    def add(key: str, value: np.ndarray) -> None:
        cols.setdefault(key, []).append(value)

    with h5py.File(Path(root) / "data" / MAIN_FILE, "r") as f:
        names = sorted(f.keys(), key=lambda n: int(n.split("_")[1]))
        for k, name in enumerate(names):
            ep = f[name]
            obs = {key: ep["observations"][key][()] for key in STATE_KEYS}
            s = state_vector(obs)
            t = len(ep["actions"])
            term = ep["terminations"][()]
            add("state", s[:-1])
            add("next_state", s[1:])
            add("action", ep["actions"][()].astype(np.float32))
            add("reward", ep["rewards"][()].astype(np.float32))
            add("terminated", term.astype(np.float32))
            add("truncated", ep["truncations"][()])
            add("episode", np.full(t, k))
            add("step", np.arange(t))
            add("success", np.full(t, bool(t and term[-1])))
            add("goal_offset", ep["infos"]["tcp_rel_goal"][()][:-1].astype(np.float32))
            if image_px is not None:
                frames = to_input(torch.from_numpy(ep["observations"][IMAGE_KEY][()]), image_px)
                add("image", frames[:-1].numpy())
                add("next_image", frames[1:].numpy())
    if not cols:
        raise ValueError(f"{root}: the dataset holds no episodes")
    out: dict[str, Any] = {k: torch.from_numpy(np.concatenate(v)) for k, v in cols.items()}
    out.setdefault("image", None)
    out.setdefault("next_image", None)
    return Transitions(**out)


def split_episodes(
    data: Transitions, held_out: float, seed: int
) -> tuple[Transitions, Transitions]:
    """(train, held-out): a random `held_out` fraction of the episodes, stratified by success
    so both sides see successes."""
    rng = np.random.default_rng(seed)
    ep = data.episode.numpy()
    succ = data.success.numpy()
    ids = np.unique(ep)
    ok = np.unique(ep[succ])
    bad = np.setdiff1d(ids, ok)
    chosen = [rng.permutation(g)[: int(round(held_out * len(g)))] for g in (ok, bad)]
    mask = torch.from_numpy(np.isin(ep, np.concatenate(chosen)))
    return data.select(~mask), data.select(mask)
