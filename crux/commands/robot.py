"""`crux robot check --cell FILE`: each device of a cell read once (`crux.robot_check`); exit 2
naming every device that did not answer and why. `crux calibrate hand-eye --cell FILE --images
DIR`: the wrist camera's extrinsics from ChArUco views (`crux.hand_eye`), into the cell file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from crux.cell_file import CellFile, cell_path, load_cell
from crux.commands.loading import EXIT_INVALID, report
from crux.problems import Problems, TreeInvalid

app = typer.Typer(no_args_is_help=True, add_completion=False, help="Bring up a robot cell.")

CellArgument = Annotated[
    str, typer.Option("--cell", help="cell file (cells/*.yaml, or NAME for cells/NAME.yaml)")
]


def cell_or_exit(spec: str) -> CellFile:
    """The validated cell file, or exit 2 after printing every problem."""
    problems = Problems()
    cell = load_cell(spec, problems)
    if cell is None:
        report(problems)
        raise typer.Exit(EXIT_INVALID)
    return cell


@app.command("check")
def check_command(cell: CellArgument) -> None:
    """Read every device of the cell once (robot, gripper, F/T sensor, camera); nothing moves."""
    from crux.robot_check import check_cell

    reports = check_cell(cell_or_exit(cell))
    width = max(len(r.device) for r in reports)
    for r in reports:
        typer.echo(f"{r.device:<{width}}  {'ok' if r.ok else 'FAILED':<6}  {r.detail}")
    failed = [r.device for r in reports if not r.ok]
    if failed:
        typer.echo(f"not ready: {', '.join(failed)}", err=True)
        raise typer.Exit(EXIT_INVALID)


calibrate_app = typer.Typer(no_args_is_help=True, add_completion=False, help="Calibrate a cell.")


@calibrate_app.command("hand-eye")
def hand_eye_command(
    cell: CellArgument,
    images: Annotated[
        Path,
        typer.Option(
            help="capture folder: views.yaml (intrinsics, board, each image's flange pose) and "
            "the images (docs/hardware.md)"
        ),
    ],
    dry_run: Annotated[bool, typer.Option(help="print the result, leave the file")] = False,
) -> None:
    """The wrist camera's pose in the flange frame from views of a fixed ChArUco board
    (cv2.calibrateHandEye, refined on the corners' reprojection), written into the cell
    file's camera.hand_eye (only those two values' text changes)."""
    from crux.hand_eye import calibrate, read_views, write_hand_eye

    found = cell_or_exit(cell)
    if found.camera is None:
        typer.echo(f"{cell}: the cell has no camera section to calibrate", err=True)
        raise typer.Exit(EXIT_INVALID)
    try:
        pictures, flanges, K, dist, board = read_views(images)
        result = calibrate(pictures, flanges, K, dist, board)
    except TreeInvalid as err:
        report(err.problems)
        raise typer.Exit(EXIT_INVALID) from None
    except ValueError as err:
        typer.echo(f"{images}: {err}", err=True)
        raise typer.Exit(EXIT_INVALID) from None
    p, q = result.camera.p, result.camera.q
    typer.echo(
        f"camera in the flange frame: position [{', '.join(f'{v:.5f}' for v in p)}] m, "
        f"quaternion [{', '.join(f'{v:.6f}' for v in q)}] from {result.views} of "
        f"{len(pictures)} views; the board's place agrees to {result.spread_mm} mm, "
        f"{result.spread_deg} deg over the views"
    )
    if not dry_run:
        path = cell_path(cell)
        try:
            write_hand_eye(path, result.camera)
        except TreeInvalid as err:
            report(err.problems)
            raise typer.Exit(EXIT_INVALID) from None
        typer.echo(f"wrote camera.hand_eye into {path}")
