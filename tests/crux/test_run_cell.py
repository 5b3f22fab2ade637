"""`crux run --cell` in a real subprocess on the stand-in cell (cells/fr3_standin.yaml): the
tree runs through the FR3 backend's loop, and Ctrl-C ends it in a controlled way: exit 130,
the tree halted, the loop's line printed as the backend closes, no traceback."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from project import ROOT

CRUX = str(Path(sys.executable).parent / "crux")


def test_ctrl_c_ends_a_run_on_the_cell_in_a_controlled_way(tmp_path: Path) -> None:
    run = subprocess.Popen(
        [CRUX, "run", "trees/lego_stack_mppe.yaml", "--task", "lego_stack", "--cell",
         "cells/fr3_standin.yaml", "--runs", str(tmp_path)],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "MUJOCO_GL": "egl"},
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob("*/trace.sqlite")):  # the tree has started ticking
            assert run.poll() is None and time.monotonic() < deadline, run.communicate()
            time.sleep(0.2)
        time.sleep(1.0)
        run.send_signal(signal.SIGINT)
        out, err = run.communicate(timeout=60)
    finally:
        run.kill()
    assert run.returncode == 130, (out, err)
    assert "Traceback" not in err and "Traceback" not in out
    assert "\nhalted: mppe/" in out and "INTERRUPTED after" in out
    assert "1 kHz loop:" in out  # the backend stopped and reported its loop
