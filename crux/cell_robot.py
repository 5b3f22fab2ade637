"""The robot `crux run --cell FILE` commands: the cell file's backend under the task's envelope.

Without a cell file a run commands the simulated cell (crux/sim_cell.py). With one: backend
`fr3_standin` puts the FR3 backend's 1 kHz loop between the envelope and the task's simulated
scene (fr3/cell.py's `standin_drive`); backend `fr3` opens the arm through pylibfranka
(`open_robot`: a real FR3, or the franka-sim protocol server) and puts the envelope, bounded
by the FR3's published joint limits, around it. Either way the FR3 backend is returned beside
the robot so the run can report its loop and stop it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from crux.cell_file import STANDIN, CellFile
from crux.task import parse_task

if TYPE_CHECKING:
    from fr3.robot import FR3Robot
    from sim.sim_robot import SimRobot
    from skills.robot import Robot


@dataclass(frozen=True)
class CellRobot:
    """What a run commands (`robot`, the envelope outermost) and the FR3 backend below it."""

    robot: Robot
    backend: FR3Robot
    sim: SimRobot | None  # the stand-in's scene

    def close(self) -> None:
        """Stop the backend's loop, then free the scene."""
        self.backend.close()
        if self.sim is not None:
            self.sim.close()


def cell_robot(data: dict[str, Any], seed: int | None, cell: CellFile) -> CellRobot:
    """The robot of `cell` under the task's envelope (`data`: the task mapping); raises
    fr3.connection.DeviceUnavailable when the arm cannot be reached."""
    from fr3.cell import open_robot, standin_drive
    from skills import hardware as hw
    from skills.safety import SafeRobot

    if cell.backend == STANDIN:
        from crux.sim_cell import build_cell
        from fr3.robot import FR3Robot

        drive, made = standin_drive(cell), []

        def kept(sim: SimRobot) -> Robot:  # the backend the drive makes, kept for the run
            made.append(drive(sim))
            return made[-1]

        built = build_cell(data, seed, drive=kept)
        assert isinstance(made[0], FR3Robot)
        return CellRobot(built.robot, made[0], built.sim)
    arm = open_robot(cell)
    joint_range = np.column_stack([hw.Q_MIN, hw.Q_MAX])
    return CellRobot(SafeRobot(arm, parse_task(data).safety, joint_range), arm, None)
