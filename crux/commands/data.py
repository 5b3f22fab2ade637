"""`crux data info|plot DATASET`, `crux data merge A B --out C`, `crux data migrate DATASET`,
`crux data export DATASET --format lerobot --out DIR`: the paper's data table, the
collection's plots, one dataset from several collections, a dataset of the earlier layout
moved to its Minari id's folder, and the LeRobotDataset layout of a dataset.

DATASET is a dataset folder (either layout), a Minari id below the data root
(MINARI_DATASETS_PATH, else data/) or an earlier path whose dataset was migrated."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import h5py
import numpy as np
import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from crux.commands.loading import report
from crux.problems import TreeInvalid
from skills.learning.dataset import (
    MAIN_FILE,
    DatasetFileError,
    episode_attrs,
    id_folder,
    locate,
)
from skills.learning.dataset import merge as merge_datasets

app = typer.Typer(no_args_is_help=True, add_completion=False, help=__doc__)

Dataset = Annotated[Path, typer.Argument(help="dataset folder (crux collect --out) or Minari id")]


def _located(dataset: Path) -> Path:
    """The dataset folder `dataset` names, or exit 2 saying where it was looked for."""
    try:
        return locate(dataset)
    except DatasetFileError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None


def summary(root: Path) -> dict[str, Any]:
    """The data table's numbers: episodes, failures, datapoints, collection time."""
    metadata, attrs = episode_attrs(root)
    steps = np.array([a["total_steps"] for a in attrs], float)
    successes = sum(bool(a.get("success")) for a in attrs)
    return {
        "dataset_id": metadata["dataset_id"],
        "episodes": len(attrs),
        "successes": successes,
        "failures": len(attrs) - successes,
        "success_rate": successes / len(attrs) if attrs else 0.0,
        "datapoints": int(steps.sum()),
        "mean_length": float(steps.mean()) if attrs else 0.0,
        "collection_time_s": float(metadata.get("collection_time_s", 0.0)),
        "episode_time_s": float(sum(a.get("wall_s", 0.0) for a in attrs)),
        "episode_cpu_s": float(sum(a.get("cpu_s", 0.0) for a in attrs)),
        "params": metadata.get("params", {}),
    }


def _hms(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}"


@app.command()
def info(dataset: Dataset) -> None:
    """Episodes, failures, datapoints and collection time (the paper's data table)."""
    dataset = _located(dataset)
    try:
        s = summary(dataset)
    except DatasetFileError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    table = Table(title=f"{s['dataset_id']} ({dataset})")
    for column in ("episodes", "successes", "failures", "datapoints", "mean length", "time"):
        table.add_column(column, justify="right")
    table.add_row(
        str(s["episodes"]),
        f"{s['successes']} ({s['success_rate']:.0%})",
        str(s["failures"]),
        str(s["datapoints"]),
        f"{s['mean_length']:.1f}",
        _hms(s["collection_time_s"]),
    )
    console = Console(highlight=False)
    if not console.is_terminal:
        console.width = 120
    console.print(table)
    if s["params"]:
        console.print(f"tree params: {s['params']}", markup=False)


def _positions(root: Path) -> np.ndarray:
    """Every recorded TCP position relative to the safe-sphere centre, (n, 3) m."""
    parts = []
    with h5py.File(Path(root) / "data" / MAIN_FILE, "r") as f:
        for key in f:
            parts.append(f[key]["infos"]["tcp_rel_safe"][()])
    return np.concatenate(parts) if parts else np.zeros((0, 3))


@app.command()
def plot(
    dataset: Dataset,
    out: Annotated[Path | None, typer.Option(help="PNG [default: DATASET/collection.png]")] = None,
) -> None:
    """Episode lengths, running success rate and coverage of the safe sphere (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dataset = _located(dataset)
    _, attrs = episode_attrs(dataset)
    if not attrs:
        typer.echo(f"{dataset} holds no episodes", err=True)
        raise typer.Exit(1)
    lengths = np.array([a["total_steps"] for a in attrs])
    ok = np.array([bool(a.get("success")) for a in attrs])
    radius = float(attrs[0].get("safe_radius", 0.0))
    pos = _positions(dataset) * 1e3
    fig, ax = plt.subplots(1, 4, figsize=(17, 4))
    idx = np.arange(len(attrs))
    ax[0].bar(idx[ok], lengths[ok], color="tab:green", label=f"success ({ok.sum()})")
    ax[0].bar(idx[~ok], lengths[~ok], color="tab:red", label=f"truncated ({(~ok).sum()})")
    ax[0].set(xlabel="episode", ylabel="steps", title="episode length")
    ax[0].legend(loc="lower right", framealpha=0.9)
    ax[1].plot(idx + 1, np.cumsum(ok) / (idx + 1), color="tab:blue")
    ax[1].set(xlabel="episodes", ylabel="success rate", ylim=(0, 1.05), title="success rate")
    for a, (i, j), names in ((ax[2], (0, 1), "xy"), (ax[3], (0, 2), "xz")):
        a.hist2d(pos[:, i], pos[:, j], bins=60, cmap="viridis", cmin=1)
        if radius:
            a.add_patch(plt.Circle((0, 0), radius * 1e3, fill=False, color="tab:red"))
        lim = max(radius * 1e3 * 1.1, float(np.abs(pos[:, [i, j]]).max(initial=1.0)))
        a.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal")
        a.set(xlabel=f"{names[0]} (mm)", ylabel=f"{names[1]} (mm)")
        a.set_title(f"safe-sphere coverage, {names} ({len(pos)} datapoints)")
    fig.tight_layout()
    target = out or Path(dataset) / "collection.png"
    target.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(target, dpi=90)
    plt.close(fig)
    typer.echo(str(target))


@app.command()
def merge(
    datasets: Annotated[list[Path], typer.Argument(help="two or more datasets")],
    out: Annotated[
        Path,
        typer.Option(help="the new dataset folder, must not exist (data/NAME: data/crux/NAME-v0)"),
    ],
) -> None:
    """One dataset from several collections of one task, episodes in the order given."""
    if len(datasets) < 2:
        typer.echo("error: give two or more datasets to merge", err=True)
        raise typer.Exit(2)
    datasets = [_located(d) for d in datasets]
    if out.exists():  # data/NAME itself: never replaced, whatever its layout
        typer.echo(f"error: {out}: already exists; merge into a new folder", err=True)
        raise typer.Exit(2)
    out = id_folder(out)
    with Progress(
        TextColumn("[bold]merge"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=Console(stderr=True),
    ) as bar:
        task = bar.add_task("merge", total=None)
        try:
            episodes, steps = merge_datasets(
                datasets, out, lambda k, n: bar.update(task, completed=k, total=n)
            )
        except (DatasetFileError, FileExistsError, ValueError) as err:
            bar.stop()
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(2) from None
    typer.echo(f"{out}: {episodes} episodes, {steps} datapoints")


@app.command()
def migrate(
    datasets: Annotated[list[Path], typer.Argument(help="datasets of the earlier layout")],
) -> None:
    """Move each dataset to its Minari id's folder (data/NAME -> data/crux/NAME-v0) and add
    what Minari's tools read (env spec, size, description); episode files are not rewritten,
    so policies' dataset sha256 still match, and the old path still names the dataset."""
    from crux.minari_meta import migrate as migrate_dataset

    for dataset in datasets:
        try:
            source, target = migrate_dataset(dataset)
        except TreeInvalid as err:
            report(err.problems)
            raise typer.Exit(2) from None
        except (DatasetFileError, FileExistsError, ValueError) as err:
            typer.echo(f"error: {err}", err=True)
            raise typer.Exit(2) from None
        moved = f"{source} -> {target}" if source != target else f"{target} (in place)"
        typer.echo(f"{moved}: Minari id {target.parent.name}/{target.name}")


@app.command()
def export(
    dataset: Dataset,
    out: Annotated[Path, typer.Option(help="the folder to write (must not exist)")],
    format_: Annotated[
        str, typer.Option("--format", help="lerobot: the LeRobotDataset v3.0 layout")
    ] = "lerobot",
) -> None:
    """Write the dataset in another tool's layout (docs/collection.md, "Export")."""
    if format_ != "lerobot":
        typer.echo(f"error: --format {format_}: the one format is lerobot", err=True)
        raise typer.Exit(2)
    from crux.lerobot_export import export_lerobot  # pyarrow: only when exporting

    dataset = _located(dataset)
    try:
        info = export_lerobot(dataset, out)
    except (DatasetFileError, FileExistsError) as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(2) from None
    typer.echo(f"{out}: LeRobotDataset {info['codebase_version']}, {info['total_episodes']} "
               f"episodes, {info['total_frames']} frames at {info['fps']} fps")  # fmt: skip
