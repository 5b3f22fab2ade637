"""`crux distil POLICY --plain DATASET --varied DATASET --out policies/NAME`: the policy's frozen
encoder distilled onto other looks (skills.learning.encoder_distil); actor and critics kept."""

from __future__ import annotations

import json
import shlex
import shutil
import sys
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from skills.learning.dataset import DatasetFileError, locate, wrist_crop
from skills.learning.policy_files import PolicyFileError, paths

EXIT_INVALID = 2


def _fail(message: str) -> typer.Exit:
    typer.echo(message, err=True)
    return typer.Exit(EXIT_INVALID)


def distil_command(
    policy: Annotated[Path, typer.Argument(help="the teacher, e.g. policies/lego_stack")],
    plain: Annotated[Path, typer.Option(help="dataset collected in the looks it was trained on")],
    varied: Annotated[
        Path,
        typer.Option(help="the same collection (tree, seed, params) under visual_randomisation"),
    ],
    out: Annotated[Path, typer.Option(help="policy stem to write, e.g. policies/lego_stack")],
    epochs: Annotated[int, typer.Option(min=1, help="passes over the pairs")] = 10,
    lr: Annotated[float, typer.Option(min=0.0, help="Adam's step size")] = 3e-4,
    seed: Annotated[int, typer.Option(min=0)] = 0,
) -> None:
    """Teach the policy's frozen wrist-crop encoder to give, for a frame under randomised looks,
    the features it gives for the same state in the plain look; write the policy with that
    encoder and the teacher's actor, critics and Q-check calibration. Needs two collections of
    the same episodes, one plain and one with `-p visual_randomisation=...`."""
    import torch  # when distilling

    from skills.learning.checkpoint import OWN_KEYS, git_commit, load_policy, save_policy
    from skills.learning.encoder_distil import (
        PairingError,
        distil_encoder,
        distil_scores,
        paired_frames,
    )
    from skills.learning.replay import dataset_hash
    from skills.learning.train import TrainJob

    started = time.monotonic()
    torch.set_num_threads(TrainJob.threads)
    try:
        agent, info = load_policy(policy)
    except (PolicyFileError, OSError) as err:
        raise _fail(f"{policy}: {err}") from None
    if agent.encoder is None or not agent.frozen_encoder:
        raise _fail(f"{policy}: no frozen wrist-crop encoder to distil (trained without images)")
    try:
        plain, varied = locate(plain), locate(varied)
        crops = [wrist_crop(plain), wrist_crop(varied)]
    except DatasetFileError as err:
        raise _fail(str(err)) from None
    if any(c != info.get("wrist_crop") for c in crops):
        raise _fail(
            f"the wrist crops differ: {policy} reads {info.get('wrist_crop')}, {plain} has "
            f"{crops[0]}, {varied} {crops[1]}: collect with the policy's task and tree"
        )
    try:
        pairs = paired_frames(plain, varied, agent.config.image_px)
    except PairingError as err:
        raise _fail(str(err)) from None
    train, held = pairs.split(TrainJob.held_out, seed)
    if not len(held) or not len(train):
        raise _fail(f"{plain}: too few episodes to hold some out: collect more (--episodes)")
    losses: list[float] = []
    console = Console(highlight=False)
    with Progress(
        TextColumn("distil"), BarColumn(), MofNCompleteColumn(),
        TextColumn("{task.fields[line]}"), TimeElapsedColumn(), console=console,
    ) as bar:  # fmt: skip
        task = bar.add_task("distil", total=epochs, line=f"{len(train)} pairs")

        def show(epoch: int, loss: float) -> None:
            losses.append(round(loss, 6))
            bar.update(task, completed=epoch, line=f"loss {loss:.4f}")

        gen = torch.Generator().manual_seed(seed)
        student = distil_encoder(
            agent.encoder, train.plain_frames, train.varied, epochs, agent.config.shift_pad,
            gen, lr=lr, on_epoch=show,
        )  # fmt: skip
    scores = distil_scores(agent.encoder, student, train, held)
    agent.encoder.load_state_dict(student.state_dict())
    record = {
        "teacher": str(policy),
        "teacher_weights_sha256": info["weights_sha256"],
        "plain_dataset": str(plain),
        "plain_dataset_sha256": dataset_hash(plain),
        "varied_dataset": str(varied),
        "varied_dataset_sha256": dataset_hash(varied),
        "epochs": epochs,
        "lr": lr,
        "pairs": len(train),
        "losses": losses,
        "held_out": scores,
        "wall_s": round(time.monotonic() - started, 1),
    }
    command = shlex.join(["crux", "distil", *sys.argv[2:]]) if len(sys.argv) > 2 else ""
    sidecar = {k: v for k, v in info.items() if k not in OWN_KEYS}
    sidecar.update(git_commit=git_commit(), command=command, distilled=record)
    stem = out.with_suffix("")
    teacher_dir, out_dir = (paths(p)[1].with_suffix(".train") for p in (policy, stem))
    if teacher_dir.is_dir() and teacher_dir.resolve() != out_dir.resolve():
        shutil.copytree(teacher_dir, out_dir, dirs_exist_ok=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "distil.json").write_text(json.dumps(record, indent=1))
    save_policy(agent, stem, sidecar)
    for look in ("plain", "varied"):
        t, s = scores[f"teacher_{look}"], scores[f"student_{look}"]
        assert isinstance(t, dict) and isinstance(s, dict)
        console.print(
            f"{look} held-out frames: the goal from the features to "
            f"{', '.join(f'{v:.2f}' for v in s['rmse_mm'])} mm, {s['rmse_yaw_deg']:.2f} deg "
            f"(the teacher's: {', '.join(f'{v:.2f}' for v in t['rmse_mm'])} mm, "
            f"{t['rmse_yaw_deg']:.2f} deg)",
            markup=False,
        )
    console.print(f"done in {record['wall_s']} s -> {stem}.safetensors", markup=False)
