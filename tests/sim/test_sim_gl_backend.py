"""Without a display and without MUJOCO_GL, the `crux` entry point renders headless with EGL
by itself and says so once (sim/gl_backend.py); before, MuJoCo's GLFW default failed."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

HEADLESS_VARS = ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")


def test_no_display_and_no_mujoco_gl_renders_with_egl_and_says_so_once(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in HEADLESS_VARS}
    png = tmp_path / "cell.png"
    done = subprocess.run(
        [sys.executable, "-m", "crux", "sim", "view", "lego_stack", "-o", str(png),
         "--height", "96"],
        env=env, capture_output=True, text=True, timeout=180, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    note = "no display: rendering headless with EGL (MUJOCO_GL=egl)"
    assert done.stderr.count(note) == 1, done.stderr
    with Image.open(png) as image:
        assert image.height == 96
        grey = np.asarray(image.convert("L"))
    assert len(np.unique(grey)) > 10  # a rendered cell, not a blank image
