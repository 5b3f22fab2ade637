"""Distil a trained policy's frozen encoder onto other looks: the same features from the wrist
crop under randomised colours, lights, tables and camera, so the actor and critics on top are
kept as they were trained.

Why: retrained on randomised collection, the Lego's policy lost 19 of 200 in distribution
(bench/RESULTS.md, "The retraining, continued"), mostly as learned inserts that never found
the studs; its encoder still localised the goal to about a millimetre. The looks never change
the physics (`sim/looks.py`), so two collections with the same tree, seed and params, one plain
and one under `visual_randomisation`, record the same states frame by frame. The student
starts as the teacher and learns to give, for the randomised frame, the teacher's features of
the plain one, and for the plain frame the teacher's own; the same random shift goes to both
frames of a pair, and the colour augmentation (`encoder.colour_augment`) to the randomised one.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import torch
from torch import Tensor

from skills.learning.encoder import CNNEncoder, colour_augment, random_shift
from skills.learning.encoder_pretrain import embed, fit, freeze
from skills.learning.replay import Transitions, load_transitions, split_episodes


class PairingError(ValueError):
    """The two collections did not record the same states (another seed, tree or params)."""


@dataclass(frozen=True)
class Pairs:
    """The plain collection (its frames, goal offsets, episodes) and its frames under the
    other looks, uint8 (N, 3, px, px), row for row."""

    plain: Transitions
    varied: Tensor

    def __len__(self) -> int:
        return len(self.plain)

    @property
    def plain_frames(self) -> Tensor:
        assert self.plain.image is not None  # loaded with images
        return self.plain.image

    def split(self, held_out: float, seed: int) -> tuple[Pairs, Pairs]:
        """(train, held-out) by episode, as `replay.split_episodes` splits a training set."""
        held = split_episodes(self.plain, held_out, seed)[1]
        mask = torch.isin(self.plain.episode, torch.unique(held.episode))
        return (
            Pairs(self.plain.select(~mask), self.varied[~mask]),
            Pairs(self.plain.select(mask), self.varied[mask]),
        )


def paired_frames(plain: Path | str, varied: Path | str, px: int) -> Pairs:
    """The frames of two collections of the same episodes; PairingError naming the first
    episode whose states differ (the actions and the goal offsets must agree exactly)."""
    a, b = load_transitions(plain, px), load_transitions(varied, px)
    assert b.image is not None
    na, nb = int(a.episode.max()) + 1, int(b.episode.max()) + 1
    if na != nb:
        raise PairingError(
            f"{plain} holds {na} episodes, {varied} {nb}: collect both with the same "
            "--episodes, --seed, tree and params (only the looks may differ)"
        )
    for k in range(na):
        ea, eb = a.episode == k, b.episode == k
        if not (
            ea.sum() == eb.sum()
            and torch.equal(a.action[ea], b.action[eb])
            and torch.equal(a.goal_offset[ea], b.goal_offset[eb])
        ):
            raise PairingError(
                f"episode {k} of {plain} and of {varied} differ (actions or goal offsets): "
                "collect both with the same --seed, tree and params (only the looks may differ)"
            )
    return Pairs(a, b.image)


def distil_encoder(
    teacher: CNNEncoder,
    plain: Tensor,
    varied: Tensor,
    epochs: int,
    shift_pad: int,
    generator: torch.Generator,
    lr: float = 3e-4,
    batch_size: int = 256,
    on_epoch: Callable[[int, float], None] | None = None,
) -> CNNEncoder:
    """A frozen student: the teacher's weights, trained so that both frames of a pair (row k
    of `plain` and of `varied`, uint8 (N, 3, px, px)) give the teacher's features of the plain
    frame (mean squared error over the features)."""
    teacher.eval()
    student = copy.deepcopy(teacher)
    for p in student.parameters():
        p.requires_grad_(True)

    def loss_of(idx: Tensor) -> Tensor:
        pair = random_shift(torch.cat([plain[idx], varied[idx]], 1), shift_pad)  # one shift
        seen, other = pair[:, :3], colour_augment(pair[:, 3:])
        with torch.no_grad():
            target = teacher(seen)
        out = student(torch.cat([seen, other]))
        return (out - torch.cat([target, target])).pow(2).mean()

    student.train()
    fit(list(student.parameters()), loss_of, len(plain), epochs, batch_size, lr, generator,
        on_epoch)  # fmt: skip
    freeze(student)
    return student


def _probe(features: Tensor, offsets: Tensor) -> Tensor:
    """Least-squares linear map (with bias) from features to goal offsets."""
    x = torch.cat([features, torch.ones(len(features), 1)], 1)
    return torch.linalg.lstsq(x, offsets).solution


def _rmse(weights: Tensor, features: Tensor, offsets: Tensor) -> dict[str, object]:
    x = torch.cat([features, torch.ones(len(features), 1)], 1)
    err = (x @ weights - offsets).pow(2).mean(0).sqrt()
    return {
        "rmse_mm": [round(float(v) * 1e3, 3) for v in err[:3]],
        "rmse_yaw_deg": round(float(torch.rad2deg(err[3])), 3),
    }


def distil_scores(
    teacher: CNNEncoder, student: CNNEncoder, train: Pairs, held: Pairs
) -> dict[str, object]:
    """On held-out pairs: how far each encoder's features are from the teacher's on the plain
    frame (RMS over the features, which lie in [-1, 1]), and how well a linear map fitted to
    the teacher's plain training features localises the goal from each (mm, deg)."""
    weights = _probe(embed(teacher, train.plain_frames), train.plain.goal_offset)
    reference = embed(teacher, held.plain_frames)
    scores: dict[str, object] = {"held_out_frames": len(held)}
    for name, encoder in (("teacher", teacher), ("student", student)):
        for look, frames in (("plain", held.plain_frames), ("varied", held.varied)):
            features = embed(encoder, frames)
            scores[f"{name}_{look}"] = {
                "feature_rms": round(float((features - reference).pow(2).mean().sqrt()), 4),
                **_rmse(weights, features, held.plain.goal_offset),
            }
    return scores
