"""`crux train DATASET --out policies/NAME [--epochs E | --steps S] [--seed N]`: offline RL."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Annotated

import typer
import yaml
from pydantic import ValidationError
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from skills.learning.config import TrainConfig
from skills.learning.dataset import DatasetFileError, locate, wrist_crop

EXIT_INVALID = 2


def _too_few(dataset: Path, episodes: int, held_out: float) -> str:
    """Why a dataset cannot be trained on: its held-out split (the encoder's and the Q check's
    scores) would be empty, and training would fail after the encoder's pre-training."""
    least = int(0.5 / held_out) + 1  # round(held_out * n) >= 1
    return (
        f"{dataset}: {episodes} episode(s) leave none held out ({held_out:.0%} of the successful "
        f"and of the failed episodes, rounded): collect until at least {least} succeeded or "
        f"{least} failed (crux collect --resume --episodes N)"
    )


def train_command(
    dataset: Annotated[
        Path, typer.Argument(help="dataset folder (crux collect --out) or Minari id")
    ],
    out: Annotated[Path, typer.Option(help="policy stem, e.g. policies/lego_stack")],
    steps: Annotated[int, typer.Option(min=0, help="training steps (utd critic + 1 actor)")] = 0,
    epochs: Annotated[
        float, typer.Option(min=0.0, help="passes of critic batches over the data")
    ] = 0.0,
    seed: Annotated[int, typer.Option(min=0)] = 0,
    image: Annotated[bool, typer.Option(help="encode the wrist crop (CNN)")] = True,
    batch_size: Annotated[int, typer.Option(min=1)] = 512,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="config override KEY=VALUE (skills.learning.config)"),
    ] = None,
    resume: Annotated[bool, typer.Option(help="continue from NAME.train/resume")] = False,
) -> None:
    """Train SAC + REDQ + LayerNorm offline on a collected dataset; writes NAME.safetensors,
    NAME.json (config, dataset hash, commit, command, metrics) and NAME.train/ (CSV, plots)."""
    from skills.learning.replay import load_transitions, split_episodes  # torch: when training
    from skills.learning.train import TrainJob, train

    if (steps > 0) == (epochs > 0):
        typer.echo("give exactly one of --steps and --epochs", err=True)
        raise typer.Exit(EXIT_INVALID)
    try:
        dataset = locate(dataset)  # a folder of either layout, an id, or a migrated path
    except DatasetFileError as err:
        typer.echo(str(err), err=True)
        raise typer.Exit(EXIT_INVALID) from None
    overrides: dict[str, object] = {}
    for item in set_ or []:
        key, eq, value = item.partition("=")
        if not eq or key not in TrainConfig.model_fields:
            known = ", ".join(TrainConfig.model_fields)
            typer.echo(f"--set {item}: expected KEY=VALUE with KEY one of: {known}", err=True)
            raise typer.Exit(EXIT_INVALID)
        try:  # a YAML scalar or list, as in a tree: 0.995 is a number, [ft] a list
            overrides[key] = yaml.safe_load(value)
        except yaml.YAMLError:
            overrides[key] = value  # the config names what it expected
    try:
        config = TrainConfig.model_validate(
            {"use_image": image, "batch_size": batch_size, **overrides}
        )
    except ValidationError as err:
        typer.echo(f"--set: {err}", err=True)
        raise typer.Exit(EXIT_INVALID) from None
    if config.use_image:
        try:
            wrist_crop(dataset)  # one crop for the whole dataset, checked before training
        except DatasetFileError as err:
            typer.echo(str(err), err=True)
            raise typer.Exit(EXIT_INVALID) from None
    data = load_transitions(dataset, None)
    if not len(split_episodes(data, TrainJob.held_out, seed)[1]):
        typer.echo(_too_few(dataset, data.episode.unique().numel(), TrainJob.held_out), err=True)
        raise typer.Exit(EXIT_INVALID)
    if epochs:
        steps = max(1, round(epochs * len(data) / (config.batch_size * config.utd)))
    command = shlex.join(["crux", "train", *sys.argv[2:]]) if len(sys.argv) > 2 else ""
    job = TrainJob(dataset, out.with_suffix(""), steps, config, seed=seed, command=command)
    console = Console(highlight=False)
    with Progress(
        TextColumn("train"), BarColumn(), MofNCompleteColumn(),
        TextColumn("{task.fields[line]}"), TimeElapsedColumn(), console=console,
    ) as bar:  # fmt: skip
        task = bar.add_task("train", total=steps, line="")

        def show(step: int, m: dict[str, float]) -> None:
            line = (
                f"critic {m['critic_loss']:.3g}  actor {m['actor_loss']:.3g}  Q {m['q_mean']:.2f}"
            )
            bar.update(task, completed=step, line=line)

        def pretrain(epoch: int, loss: float) -> None:
            bar.update(task, line=f"encoder pre-training: epoch {epoch}, loss {loss:.3f}")

        sidecar = train(job, resume=resume, on_progress=show, on_pretrain=pretrain)
    qs = sidecar["q_success_held_out"]
    console.print(
        f"done: {sidecar['steps']} steps in {sidecar['train_wall_s']} s -> {job.out}.safetensors; "
        f"q_success on {qs['episodes']} held-out episodes: precision {qs['precision']:.2f} "
        f"recall {qs['recall']:.2f}",
        markup=False,
    )
    cal = sidecar["q_success_calibrated"]
    rep, veto = cal["report_split"], cal["ensemble_veto"]
    console.print(
        f"calibrated (scale {cal['scale']:g}, picked on {cal['calibration_split']['episodes']} "
        f"of them): precision {rep['precision']:.2f} recall {rep['recall']:.2f} on the other "
        f"{rep['episodes']}; ensemble veto "
        + ("none (gains nothing)" if veto["max_spread"] is None else
           f"std > {veto['max_spread']:g} R: precision {veto['report_split']['precision']:.2f} "
           f"recall {veto['report_split']['recall']:.2f}")
        + f", {'on' if veto['enabled'] else 'off'}",
        markup=False,
    )  # fmt: skip
    probe = sidecar["encoder"].get("held_out")
    if probe:
        console.print(
            f"frozen encoder localises the goal on held-out frames to "
            f"{', '.join(f'{v:.2f}' for v in probe['rmse_mm'])} mm (x, y, z RMSE), "
            f"{probe['rmse_yaw_deg']:.2f} deg yaw (guessing the mean: "
            f"{', '.join(f'{v:.2f}' for v in probe['spread_mm'])} mm)",
            markup=False,
        )
