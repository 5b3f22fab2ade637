"""`crux sim ...`: look at the simulated cell and its scenes."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from PIL import Image

from crux.commands.loading import require_rendering

app = typer.Typer(no_args_is_help=True, add_completion=False, help=__doc__)


def view_image(
    scene_name: str, seed: int = 0, fixture: bool = False, home: bool = False, height: int = 480
) -> Image.Image:
    """Overview (4:3, `height` pixels) and wrist images side by side.

    The wrist camera keeps its own resolution (the policy's input) and is scaled up without
    smoothing; the arm is at the pre-grasp pose above the pick object unless `home`.
    """
    from sim.cell import CameraConfig
    from sim.scenes import make_scene
    from sim.scripted import ScriptedInsertion
    from sim.sim_robot import SimRobot, SimRobotConfig
    from skills.robot import Pose

    base = SimRobotConfig()
    camera = CameraConfig(round(height * 4 / 3), height, base.overview.fovy)
    config = SimRobotConfig(overview=camera)
    robot = SimRobot(make_scene(scene_name), seed=seed, fixture=fixture, config=config)
    try:
        if not home:
            script = ScriptedInsertion(robot, robot.ground_truth)
            grasp = script.grasp_tcp()
            up = np.array([0.0, 0.0, script.config.approach_height])
            for _ in script.move_to(Pose(grasp.p + up, grasp.q)):
                pass
        overview = Image.fromarray(robot.capture("overview").rgb)
        wrist = Image.fromarray(robot.capture("wrist").rgb)
    finally:
        robot.close()
    h = overview.height
    wrist = wrist.resize((round(wrist.width * h / wrist.height), h), Image.Resampling.NEAREST)
    out = Image.new("RGB", (overview.width + wrist.width, h))
    out.paste(overview, (0, 0))
    out.paste(wrist, (overview.width, 0))
    return out


@app.callback()
def main() -> None:
    """Look at the simulated cell and its scenes."""


@app.command()
def view(
    scene: Annotated[str, typer.Argument(help="scene name, e.g. lego_stack or peg_in_hole")],
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG file to write")],
    seed: Annotated[int, typer.Option(help="randomisation seed of the pick object")] = 0,
    fixture: Annotated[bool, typer.Option(help="fixed object poses (data collection)")] = False,
    home: Annotated[bool, typer.Option(help="arm at home, not at the pre-grasp pose")] = False,
    height: Annotated[int, typer.Option(min=64, max=2048, help="image height, pixels")] = 480,
) -> None:
    """Write the overview and wrist camera images of SCENE side by side to a PNG."""
    from sim.scenes import SCENES

    if scene not in SCENES:
        raise typer.BadParameter(f"unknown scene {scene!r}; known: {', '.join(sorted(SCENES))}")
    require_rendering()
    image = view_image(scene, seed=seed, fixture=fixture, home=home, height=height)
    output.parent.mkdir(parents=True, exist_ok=True)
    image.save(output)
    typer.echo(f"wrote {output} ({image.width}x{image.height})")
