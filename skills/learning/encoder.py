"""The wrist crop -> `image_dim` features: a small CNN trained from scratch through the critic
loss, with random-shift augmentation (DrQ; no pretrained weights can be downloaded here)."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn


def to_input(images: Tensor, px: int) -> Tensor:
    """uint8 (B, H, W, 3) crops -> uint8 (B, 3, px, px): the one resize, in training and
    deployment alike (area averaging, so a 64-px crop becomes exact 2x2 means)."""
    x = images.permute(0, 3, 1, 2).float()
    if x.shape[-1] != px:
        x = F.interpolate(x, size=(px, px), mode="area")
    return x.round().clamp(0, 255).to(torch.uint8)


def random_shift(x: Tensor, pad: int) -> Tensor:
    """Replicate-pad by `pad` and crop back at a random offset per image (DrQ's augmentation)."""
    if pad == 0:
        return x
    b, _, h, w = x.shape
    padded = F.pad(x, (pad, pad, pad, pad), mode="replicate")
    dx = torch.randint(0, 2 * pad + 1, (b,), device=x.device)
    dy = torch.randint(0, 2 * pad + 1, (b,), device=x.device)
    rows = (dy[:, None] + torch.arange(h, device=x.device)[None]).view(b, 1, h, 1)
    cols = (dx[:, None] + torch.arange(w, device=x.device)[None]).view(b, 1, 1, w)
    batch = torch.arange(b, device=x.device).view(b, 1, 1, 1)
    chan = torch.arange(x.shape[1], device=x.device).view(1, -1, 1, 1)
    return padded[batch, chan, rows, cols]


class CNNEncoder(nn.Module):
    """3 conv layers -> 4x4 average pool -> Linear -> LayerNorm -> tanh (SERL's head shape)."""

    def __init__(self, out_dim: int, channels: int = 32):
        super().__init__()
        self.out_dim = out_dim
        self.conv = nn.Sequential(
            nn.Conv2d(3, channels, 3, stride=2),
            nn.ReLU(),
            nn.Conv2d(channels, channels, 3, stride=2),
            nn.ReLU(),
            nn.Conv2d(channels, channels, 3, stride=1),
            nn.ReLU(),
            nn.AdaptiveAvgPool2d(4),
            nn.Flatten(),
        )
        self.head = nn.Sequential(
            nn.Linear(16 * channels, out_dim), nn.LayerNorm(out_dim), nn.Tanh()
        )

    def forward(self, x: Tensor) -> Tensor:
        """uint8 (B, 3, px, px) -> (B, out_dim) in [-1, 1]."""
        return self.head(self.conv(x.float() / 127.5 - 1.0))
