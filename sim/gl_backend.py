"""Which OpenGL backend MuJoCo renders with: EGL (headless) when there is no display.

MuJoCo picks its backend from `MUJOCO_GL` once, when `mujoco` is first imported; without a
display its default (GLFW) cannot open a context, and worker processes have died with
`__cxa_guard_acquire detected recursive initialization` instead of an error. So the `crux`
entry point calls `choose()` before anything imports mujoco, and the commands that render
ask `problem()` before they start.
"""

from __future__ import annotations

import ctypes.util
import os

# The backend this process picked for itself (None: the user's MUJOCO_GL, or a display).
chosen: str | None = None


def _has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _headless() -> str | None:
    """The headless backend whose library is installed: EGL first, then OSMesa."""
    for backend, library in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if ctypes.util.find_library(library):
            return backend
    return None


def choose() -> None:
    """Without MUJOCO_GL and without a display, render with EGL (or OSMesa) if installed.

    Must run before `mujoco` is imported; child processes inherit the choice."""
    global chosen
    if os.environ.get("MUJOCO_GL") or _has_display():
        return
    backend = _headless()
    if backend is not None:
        os.environ["MUJOCO_GL"] = os.environ["PYOPENGL_PLATFORM"] = backend
        chosen = backend


def problem() -> str | None:
    """Why nothing can be rendered here, or None when it can."""
    if os.environ.get("MUJOCO_GL") or _has_display():
        return None
    backend = _headless()
    if backend is not None:  # mujoco was imported before `choose` could run (not `crux`)
        return f"no display: set MUJOCO_GL={backend} (headless rendering) before running"
    return (
        "no display, and neither EGL nor OSMesa is installed: install Debian's libegl1 "
        "(apt-get install libegl1) for headless rendering, or set MUJOCO_GL"
    )


def note() -> str | None:
    """The one line that says this process chose headless rendering itself."""
    if chosen is None:
        return None
    return f"no display: rendering headless with {chosen.upper()} (MUJOCO_GL={chosen})"
