"""Pre-train the wrist-crop CNN to say where the goal is, then freeze it (the default encoder).

Why: on two CPU cores a CNN trained through the TD loss (DrQ) costs ~6x a state-only step and
needs far more updates than we can afford before its features localise anything. The crop's
useful content is geometric: where the held part sits relative to the target. Collection knows
that offset exactly (`infos/tcp_rel_goal`: the TCP relative to the fixture goal, dx dy dz dyaw),
so the encoder is trained by supervised regression of it from the crop, with the same random
shift augmentation (which forces it to read relative positions, not where the crop was
centred: at deployment the crop is centred on an estimate). Its `image_dim` features are then
frozen and precomputed once per frame, and SAC trains on state + features at state-only cost.
The offset is only a training label; the policy never observes it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor, nn

from skills.learning.encoder import CNNEncoder, random_shift


@dataclass
class Probe:
    """The pre-training's linear head and the offsets' standardisation (scores the features)."""

    head: nn.Linear
    mean: Tensor
    std: Tensor


@dataclass
class ProbeScore:
    """How well the frozen features localise the goal on held-out frames."""

    rmse_mm: list[float]  # dx, dy, dz (mm)
    rmse_yaw_deg: float
    spread_mm: list[float]  # the labels' std: the RMSE of always guessing their mean

    def as_dict(self) -> dict[str, object]:
        return {
            "rmse_mm": [round(v, 3) for v in self.rmse_mm],
            "rmse_yaw_deg": round(self.rmse_yaw_deg, 3),
            "spread_mm": [round(v, 3) for v in self.spread_mm],
        }


def fit(
    params: list[nn.Parameter],
    loss_of: Callable[[Tensor], Tensor],
    n: int,
    epochs: int,
    batch_size: int,
    lr: float,
    generator: torch.Generator,
    on_epoch: Callable[[int, float], None] | None,
) -> None:
    """Adam on `params` over `epochs` shuffled passes of `n` rows; `loss_of(rows)` is one
    batch's loss, `on_epoch(epoch, mean loss)` reports each pass."""
    opt = torch.optim.Adam(params, lr=lr)
    for epoch in range(epochs):
        order = torch.randperm(n, generator=generator)
        total = 0.0
        for start in range(0, n, batch_size):
            idx = order[start : start + batch_size]
            loss = loss_of(idx)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        if on_epoch:
            on_epoch(epoch + 1, total / n)


def freeze(encoder: CNNEncoder) -> None:
    """Eval mode, no gradients: the features SAC trains on are fixed from here on."""
    encoder.eval()
    for p in encoder.parameters():
        p.requires_grad_(False)


def pretrain_encoder(
    encoder: CNNEncoder,
    images: Tensor,
    offsets: Tensor,
    epochs: int,
    shift_pad: int,
    generator: torch.Generator,
    batch_size: int = 256,
    lr: float = 1e-3,
    on_epoch: Callable[[int, float], None] | None = None,
    augment: Callable[[Tensor], Tensor] | None = None,
) -> Probe:
    """Fit `encoder` + a linear head to regress standardised `offsets` (N, 4) from uint8
    `images` (N, C, px, px); freeze the encoder; the head comes back only to score it.
    `augment` (e.g. `colour_augment`) changes each batch before the random shift."""
    mean, std = offsets.mean(0), offsets.std(0).clamp_min(1e-6)
    target = (offsets - mean) / std
    head = nn.Linear(encoder.out_dim, offsets.shape[1])

    def loss_of(idx: Tensor) -> Tensor:
        batch = images[idx] if augment is None else augment(images[idx])
        pred = head(encoder(random_shift(batch, shift_pad)))
        return (pred - target[idx]).pow(2).mean()

    encoder.train()
    fit([*encoder.parameters(), *head.parameters()], loss_of, len(images), epochs, batch_size,
        lr, generator, on_epoch)  # fmt: skip
    freeze(encoder)
    return Probe(head, mean, std)


@torch.no_grad()
def embed(encoder: CNNEncoder, images: Tensor, chunk: int = 2048) -> Tensor:
    """The frozen features of every frame, (N, image_dim) float32."""
    return torch.cat([encoder(images[i : i + chunk]) for i in range(0, len(images), chunk)])


@torch.no_grad()
def probe_score(encoder: CNNEncoder, probe: Probe, images: Tensor, offsets: Tensor) -> ProbeScore:
    """RMSE of the pre-training head on frames it never saw (e.g. held-out episodes)."""
    pred = probe.head(embed(encoder, images)) * probe.std + probe.mean
    err = (pred - offsets).pow(2).mean(0).sqrt()
    spread = offsets.std(0)
    return ProbeScore(
        [float(v) * 1e3 for v in err[:3]],
        float(torch.rad2deg(err[3])),
        [float(v) * 1e3 for v in spread[:3]],
    )
