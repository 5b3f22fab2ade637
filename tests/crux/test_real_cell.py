"""On the robot (CRUX_CELL=cells/<your cell>.yaml; skipped otherwise, in CI included): every
device of the cell answers, and the FR3 backend's 1 kHz loop holds the arm still within the
missed-cycle bound. docs/hardware.md lists these and what each proves."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from project import ROOT
from real_cell import REAL_CELL, real_cell

from crux.cell_file import load_cell
from crux.problems import Problems
from fr3.cell import open_robot

CRUX = str(Path(sys.executable).parent / "crux")
HOLD_S = 2.0


@REAL_CELL
def test_every_device_of_the_cell_answers() -> None:
    done = subprocess.run(
        [CRUX, "robot", "check", "--cell", str(real_cell())],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stdout + done.stderr


@REAL_CELL
def test_the_loop_holds_the_arm_still_on_the_robots_clock() -> None:
    cell = load_cell(real_cell(), Problems())
    assert cell is not None and cell.backend == "fr3"
    robot = open_robot(cell, handle_signals=False)
    try:
        start = robot.state().ee_pose
        deadline = time.monotonic() + HOLD_S
        while time.monotonic() < deadline:
            robot.step()
        assert robot.fault is None, robot.fault
        moved = float(np.linalg.norm(np.asarray(robot.state().ee_pose.p) - start.p))
    finally:
        robot.close()
    loop = robot.loop_report()
    assert loop["cycles"] >= 0.95 * HOLD_S * 1000
    assert loop["period_ms"]["p99"] < 1.5  # the backend's missed-cycle bound
    assert moved < 0.002  # m: held, not drifting
