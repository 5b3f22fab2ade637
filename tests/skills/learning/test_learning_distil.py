"""Distilling a policy's frozen encoder onto other looks (skills.learning.encoder_distil) and
`crux distil` end to end on small datasets written by the collection's writer."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from random_episodes import random_episode
from safetensors.torch import load_file
from torch_threads import one_thread  # noqa: F401 (autouse fixture)
from typer.testing import CliRunner

from crux.cli import app
from skills.learning.dataset import DatasetWriter
from skills.learning.encoder import CNNEncoder
from skills.learning.encoder_distil import distil_encoder
from skills.learning.encoder_pretrain import embed, pretrain_encoder
from skills.learning.policy import Policy

PX = 32


def scenes(n: int, gen: torch.Generator) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Masks of a 'hole' and a 'part' (N, PX, PX) and the label (the part's offset from the
    hole, 1 px = 1 mm); both jittered together, so only their relative position tells it."""
    hole = torch.zeros(n, PX, PX, dtype=torch.bool)
    part = torch.zeros(n, PX, PX, dtype=torch.bool)
    offset = torch.randint(-6, 7, (n, 2), generator=gen)
    jitter = torch.randint(-5, 6, (n, 2), generator=gen)
    for i in range(n):
        hy, hx = 13 + jitter[i]
        py, px = hy + offset[i, 0], hx + offset[i, 1]
        hole[i, hy : hy + 6, hx : hx + 6] = True
        part[i, py + 1 : py + 5, px + 1 : px + 5] = True
    labels = torch.zeros(n, 4)
    labels[:, :2] = offset.float() * 1e-3
    return hole, part, labels


def paint(hole: torch.Tensor, part: torch.Tensor, colours: torch.Tensor) -> torch.Tensor:
    """uint8 (N, 3, PX, PX): per image a background, a hole and a part colour (N, 3, 3)."""
    bg, h, p = (colours[:, k, :, None, None] for k in range(3))
    image = torch.where(hole[:, None], h, bg)
    return torch.where(part[:, None], p, image).to(torch.uint8)


def plain_look(n: int) -> torch.Tensor:
    """The look the teacher was trained in: black background, blue hole, red part."""
    return torch.tensor([[0, 0, 0], [0, 0, 255], [255, 0, 0]]).expand(n, 3, 3)


def test_the_student_reads_the_teachers_features_in_looks_it_never_saw() -> None:
    torch.manual_seed(0)
    gen = torch.Generator().manual_seed(0)
    hole, part, labels = scenes(2400, gen)
    plain = paint(hole, part, plain_look(2400))
    teacher = CNNEncoder(16)
    pretrain_encoder(teacher, plain[:2000], labels[:2000], 8, 2, gen)
    # training looks: random colours for all three; held out: a grey table, a yellow hole and
    # a cyan part, a scheme no training image had
    varied = paint(hole, part, torch.randint(0, 256, (2400, 3, 3), generator=gen))
    unseen = torch.tensor([[128, 128, 128], [230, 220, 40], [40, 220, 230]]).expand(400, 3, 3)
    held = paint(hole[2000:], part[2000:], unseen)
    student = distil_encoder(teacher, plain[:2000], varied[:2000], 8, 2, gen, lr=1e-3)

    target = embed(teacher, plain[2000:])

    def rms(features: torch.Tensor) -> float:
        return float((features - target).pow(2).mean().sqrt())

    # the teacher's features of the unseen look are as far from its plain ones as features can
    # be (RMS ~1 in [-1, 1]); the student's come nearer (~0.7 here: a tiny CNN, 8 epochs; on
    # the Lego's wrist crops, bench/RESULTS.md) and stay close on the plain look (~0.1)
    before, after = rms(embed(teacher, held)), rms(embed(student, held))
    assert before > 0.8 and after < 0.8 * before, (before, after)
    assert rms(embed(student, plain[2000:])) < 0.2
    assert not any(p.requires_grad for p in student.parameters())  # frozen, like the teacher
    assert all(p.requires_grad is False for p in teacher.parameters())


def _write(root: Path, seed: int, recolour: bool) -> Path:
    """Ten random episodes (seeded); `recolour` inverts every wrist frame (another look of the
    same states)."""
    writer = DatasetWriter.create(root, crop_px=16, dataset_id=f"test/{root.name}-v0")
    rng = np.random.default_rng(seed)
    for k in range(10):
        episode = random_episode(rng, 12, success=k % 3 == 0)
        if recolour:
            episode.observations["wrist"] = 255 - episode.observations["wrist"]
        writer.append(episode)
    return root


@pytest.fixture(scope="module")
def teacher(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    """(policy stem, its plain dataset, the same episodes in another look)."""
    root = tmp_path_factory.mktemp("distil")
    plain = _write(root / "plain", 0, recolour=False)
    varied = _write(root / "varied", 0, recolour=True)
    stem = root / "policies" / "tiny"
    args = ["train", str(plain), "--out", str(stem), "--steps", "3", "--batch-size", "16"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    return stem, plain, varied


def test_crux_distil_keeps_actor_and_critics_and_records_what_it_did(
    teacher: tuple[Path, Path, Path], tmp_path: Path
) -> None:
    stem, plain, varied = teacher
    out = tmp_path / "student"
    args = ["distil", str(stem), "--plain", str(plain), "--varied", str(varied)]
    result = CliRunner().invoke(app, [*args, "--out", str(out), "--epochs", "2"])
    assert result.exit_code == 0, result.output
    assert "varied held-out frames: the goal from the features to" in result.output
    old = load_file(stem.with_suffix(".safetensors"))
    new = load_file(out.with_suffix(".safetensors"))
    assert old.keys() == new.keys()
    changed = {k for k in old if not torch.equal(old[k], new[k])}
    assert changed and all(k.startswith("encoder.") for k in changed), changed
    info = json.loads(out.with_suffix(".json").read_text())
    record = info["distilled"]
    assert record["teacher"] == str(stem) and len(record["losses"]) == 2
    assert len(record["varied_dataset_sha256"]) == 64
    assert {"teacher_varied", "student_varied"} <= record["held_out"].keys()
    teacher_info = json.loads(stem.with_suffix(".json").read_text())
    assert info["q_success_calibrated"] == teacher_info["q_success_calibrated"]  # kept
    assert (out.with_suffix(".train") / "distil.json").is_file()
    assert Policy(out).config == Policy(stem).config  # loads, sha256 and all


def test_crux_distil_refuses_collections_of_different_episodes(
    teacher: tuple[Path, Path, Path], tmp_path: Path
) -> None:
    stem, plain, _ = teacher
    other = _write(tmp_path / "other", 1, recolour=True)  # another seed: other actions
    args = ["distil", str(stem), "--plain", str(plain), "--varied", str(other)]
    result = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "s")])
    assert result.exit_code == 2
    assert "episode 0 of" in result.output and "same --seed" in result.output
    assert not (tmp_path / "s.safetensors").exists()
