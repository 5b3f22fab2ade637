"""The learner's modules in one place: what a checkpoint holds and what `policy.py` loads.

Observation -> network input: the state (F/T, controller error, TCP twist, previous action:
`STATE_KEYS`, the collection's observation keys) standardised with the dataset's statistics,
concatenated with the encoded wrist crop. Either the encoder is pre-trained and frozen
(`encoder_training: goal_offset`: training passes its precomputed float features instead of
the uint8 crop) or the critics own it (`td`: trained by the TD loss, as in DrQ/SERL, with a
Polyak target copy); the actor reads its features detached.
"""

from __future__ import annotations

import copy

import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor, nn

from skills.learning.config import TrainConfig
from skills.learning.encoder import CNNEncoder, random_shift
from skills.learning.networks import Actor, StackedCritics

STATE_KEYS = ("ft", "ctrl_error", "ee_velocity", "prev_action")
IMAGE_KEY = "wrist"


def state_vector(obs: dict[str, NDArray]) -> NDArray[np.float32]:
    """The state part of one observation (or a (T, ...) stack of them), concatenated."""
    return np.concatenate([np.asarray(obs[k], np.float32) for k in STATE_KEYS], -1)


def state_columns(keys: tuple[str, ...], act_dim: int) -> list[int]:
    """Columns of `state_vector`'s output that hold `keys` (F/T, error, twist: 6 each)."""
    widths = {"ft": 6, "ctrl_error": 6, "ee_velocity": 6, "prev_action": act_dim}
    columns: list[int] = []
    start = 0
    for key in STATE_KEYS:
        if key in keys:
            columns.extend(range(start, start + widths[key]))
        start += widths[key]
    return columns


class Agent(nn.Module):
    """Encoder, actor, critic ensemble and their Polyak targets, plus the state statistics."""

    state_mean: Tensor  # buffers (saved with the weights), registered in __init__
    state_std: Tensor

    def __init__(self, state_dim: int, act_dim: int, config: TrainConfig):
        super().__init__()
        self.config = config
        c = config
        self.register_buffer("state_mean", torch.zeros(state_dim))
        self.register_buffer("state_std", torch.ones(state_dim))
        # The whole state is standardised; the networks read only the configured keys.
        self.columns = None
        if set(c.observations) != set(STATE_KEYS):
            self.columns = torch.tensor(state_columns(c.observations, act_dim))
        dim = state_dim if self.columns is None else len(self.columns)
        img = c.image_dim if c.use_image else 0
        self.encoder = CNNEncoder(c.image_dim) if c.use_image else None
        self.actor = Actor(dim + img, act_dim, c.hidden, (c.log_std_min, c.log_std_max))
        self.critics = StackedCritics(c.n_critics, dim + img + act_dim, c.hidden)
        self.frozen_encoder = c.use_image and c.encoder_training == "goal_offset"
        self.target_encoder = None if self.frozen_encoder else copy.deepcopy(self.encoder)
        self.target_critics = copy.deepcopy(self.critics)
        for p in self.target_parameters():
            p.requires_grad_(False)

    def target_parameters(self) -> list[Tensor]:
        mods = [self.target_critics] + ([self.target_encoder] if self.target_encoder else [])
        return [p for m in mods for p in m.parameters()]

    def online_critic_parameters(self) -> list[Tensor]:
        trained = self.encoder if self.target_encoder else None  # a frozen one is not
        mods = [self.critics] + ([trained] if trained else [])
        return [p for m in mods for p in m.parameters()]

    def set_statistics(self, states: NDArray) -> None:
        """Standardise with the training data's per-dimension mean and std (floored)."""
        self.state_mean.copy_(torch.as_tensor(states.mean(0), dtype=torch.float32))
        self.state_std.copy_(torch.as_tensor(np.maximum(states.std(0), 1e-3), dtype=torch.float32))

    def features(
        self, state: Tensor, image: Tensor | None, target: bool = False, augment: bool = False
    ) -> Tensor:
        """Network input: standardised state (+ encoded crop, by the target encoder if asked;
        a float `image` is the frozen encoder's precomputed features, used as they are)."""
        x = (state - self.state_mean) / self.state_std
        if self.columns is not None:
            x = x[..., self.columns]
        if self.encoder is None:
            return x
        assert image is not None, "this agent encodes the wrist crop: pass it"
        if image.is_floating_point():
            assert self.frozen_encoder, "precomputed features need a frozen encoder"
            return torch.cat([x, image], -1)
        encoder = self.target_encoder if target and self.target_encoder else self.encoder
        if augment:
            image = random_shift(image, self.config.shift_pad)
        return torch.cat([x, encoder(image)], -1)

    @torch.no_grad()
    def polyak_update(self) -> None:
        """target <- polyak * target + (1 - polyak) * online, critics and encoder."""
        online = self.online_critic_parameters()
        torch._foreach_lerp_(self.target_parameters(), online, 1.0 - self.config.polyak)
