"""Training-step throughput of the offline learner on synthetic batches (no dataset needed).

One step = `utd` critic updates + 1 actor update at the paper's batch size; prints ms per step
and critic updates per second, with and without the image encoder, per torch thread count.
Run: .venv/bin/python bench/train_speed.py [--steps 20] [--px 32]
"""

from __future__ import annotations

import argparse
import time

import torch

from skills.learning.agent import Agent
from skills.learning.config import TrainConfig
from skills.learning.sac import Batch, make_optimisers, train_step

STATE_DIM, ACT_DIM = 22, 4


def batch(config: TrainConfig) -> Batch:
    b, px = config.batch_size, config.image_px
    img = (
        (lambda: torch.randint(0, 256, (b, 3, px, px), dtype=torch.uint8))
        if config.use_image
        else (lambda: None)
    )  # noqa: E501
    return Batch(
        torch.randn(b, STATE_DIM), img(), torch.rand(b, ACT_DIM) * 2 - 1, torch.zeros(b),
        torch.randn(b, STATE_DIM), img(), torch.zeros(b),
    )  # fmt: skip


def measure(config: TrainConfig, steps: int) -> float:
    """ms per training step (after 3 warm-up steps)."""
    agent = Agent(STATE_DIM, ACT_DIM, config)
    opt = make_optimisers(agent)
    batches = [batch(config) for _ in range(config.utd + 1)]
    for _ in range(3):
        train_step(agent, opt, batches)
    t = time.perf_counter()
    for _ in range(steps):
        train_step(agent, opt, batches)
    return (time.perf_counter() - t) / steps * 1e3


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--px", type=int, default=32)
    args = ap.parse_args()
    for threads in (1, 2):
        torch.set_num_threads(threads)
        for use_image in (False, True):
            cfg = TrainConfig(use_image=use_image, image_px=args.px)
            ms = measure(cfg, args.steps)
            print(
                f"threads={threads} image={use_image} px={args.px}: {ms:.1f} ms/step, "
                f"{cfg.utd / ms * 1e3:.0f} critic updates/s"
            )


if __name__ == "__main__":
    main()
