"""`crux robot check`: read every device of a cell once and say, for each, what it answered.

Bring-up before a first run: the arm (its state through libfranka), the hand (its width), the
wrist F/T sensor and the wrist camera, each tried even when another failed, so one call names
every device that is not ready and why (an address that refuses, an extra not installed, a
serial not found). Nothing moves: the arm and the hand are only read.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from crux.cell_file import STANDIN, CellFile
from fr3.connection import DeviceUnavailable, require

CAMERA_TIMEOUT_MS = 5000


@dataclass(frozen=True)
class DeviceReport:
    """One device's answer: `ok` with what it read, or why it could not be read."""

    device: str
    ok: bool
    detail: str


def _robot(cell: CellFile) -> str:
    franka = require("pylibfranka", "robot")
    realtime = {"enforce": franka.RealtimeConfig.kEnforce, "ignore": franka.RealtimeConfig.kIgnore}
    robot = franka.Robot(cell.robot.host, realtime[cell.robot.realtime])
    state = robot.read_once()
    q = ", ".join(f"{v:.3f}" for v in state.q)
    return f"{cell.robot.host}: mode {state.robot_mode.name}, q = [{q}] rad"


def _gripper(cell: CellFile) -> str:
    franka = require("pylibfranka", "gripper")
    state = franka.Gripper(cell.robot.host).read_once()
    return f"{cell.robot.host}: width {state.width * 1000:.1f} of {state.max_width * 1000:.1f} mm"


def _ft_sensor(cell: CellFile) -> str:
    assert cell.ft_sensor is not None
    require("bota_driver", "F/T sensor")
    raise DeviceUnavailable(
        f"F/T sensor {cell.ft_sensor.serial}: bota_driver is installed, but Crux has no reader "
        "for it yet (docs/hardware.md)"
    )


def _camera(cell: CellFile) -> str:
    assert cell.camera is not None
    rs = require("pyrealsense2", "camera")
    serial = cell.camera.serial
    found = [d.get_info(rs.camera_info.serial_number) for d in rs.context().query_devices()]
    if serial not in found:
        listed = ", ".join(found) or "none"
        raise DeviceUnavailable(f"no RealSense with serial {serial} (connected: {listed})")
    config = rs.config()
    config.enable_device(serial)
    config.enable_stream(rs.stream.color)
    config.enable_stream(rs.stream.depth)
    pipeline = rs.pipeline()
    pipeline.start(config)
    try:
        frames = pipeline.wait_for_frames(CAMERA_TIMEOUT_MS)
        sizes = [
            (f.get_width(), f.get_height())
            for f in (frames.get_color_frame(), frames.get_depth_frame())
        ]
        return f"{serial}: colour {sizes[0][0]}x{sizes[0][1]}, depth {sizes[1][0]}x{sizes[1][1]}"
    finally:
        pipeline.stop()


def check_cell(cell: CellFile) -> list[DeviceReport]:
    """Every device of `cell`, read once, in order: robot, gripper, F/T sensor, camera."""
    if cell.backend == STANDIN:
        return [DeviceReport("robot", True, "the stand-in: the task's simulated scene plays it")]
    checks: list[tuple[str, Callable[[CellFile], str]]] = [("robot", _robot), ("gripper", _gripper)]
    if cell.ft_sensor is not None:
        checks.append(("F/T sensor", _ft_sensor))
    if cell.camera is not None:
        checks.append(("camera", _camera))
    reports = []
    for device, read in checks:
        try:
            reports.append(DeviceReport(device, True, read(cell)))
        except DeviceUnavailable as err:
            reports.append(DeviceReport(device, False, str(err).removeprefix(f"{device}: ")))
        except Exception as err:  # a driver's own error (libfranka's, librealsense's): say it
            reports.append(DeviceReport(device, False, _reason(cell, device, err)))
    return reports


def _reason(cell: CellFile, device: str, err: Exception) -> str:
    """libfranka's words for what went wrong, with the host; "could not reach" only when the
    network said so (a real-time kernel missing under `realtime: enforce` is not that)."""
    text = str(err).removeprefix("libfranka: ").strip() or type(err).__name__
    if device not in ("robot", "gripper"):
        return text
    if type(err).__name__ == "NetworkException":
        return f"could not reach {cell.robot.host}: {cell.robot.unreachable(text)}"
    return f"{cell.robot.host}: {text}"
