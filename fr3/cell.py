"""From a cell file (crux/cell_file.py's `CellFile`) to the FR3 backend: the loop's limits, the
arm over pylibfranka with the wrist devices the cell names (`open_robot`: the Bota F/T sensor,
the D405 as the `wrist` camera), or the stand-in driving a simulated scene (`standin_drive`,
for `crux.sim_cell.build_cell(drive=...)`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from fr3.connection import DeviceUnavailable, WrenchSensor, WristCamera, require
from fr3.robot import CollisionBehavior, FR3Robot, LoopConfig
from skills.robot import Pose

if TYPE_CHECKING:
    from crux.cell_file import CellFile
    from sim.sim_robot import SimRobot
    from skills.robot import Robot

WRIST = "wrist"  # the camera's name: the one trees and task specs use


def loop_config(cell: CellFile, **overrides: Any) -> LoopConfig:
    """The cell's collision thresholds and torque rate in the loop's config (`overrides`:
    LoopConfig's other fields)."""
    r = cell.robot  # its tcp is the Hand's: crux/cell_file.py refuses any other
    c = r.collision
    collision = CollisionBehavior(
        tuple(c.lower_torque), tuple(c.upper_torque), tuple(c.lower_force), tuple(c.upper_force)
    )
    return replace(LoopConfig(collision=collision, torque_rate=r.torque_rate), **overrides)


def open_ft_sensor(cell: CellFile) -> WrenchSensor:
    """The cell's Bota F/T sensor, streaming (fr3/bota.py)."""
    from fr3.bota import BotaFT

    assert cell.ft_sensor is not None
    return BotaFT.open(cell.ft_sensor.serial, cell.ft_sensor.port)


def open_camera(cell: CellFile) -> WristCamera:
    """The cell's D405 on its hand-eye mount, streaming (fr3/realsense.py)."""
    from fr3.realsense import D405

    assert cell.camera is not None
    mount = cell.camera.hand_eye
    return D405.open(cell.camera.serial, Pose(mount.position, mount.quaternion))


def open_robot(cell: CellFile, **overrides: Any) -> FR3Robot:
    """The arm and hand at `robot.host` through pylibfranka with the wrist devices the cell
    names, started (its loop's thread runs).

    Raises DeviceUnavailable naming the device and why, opening the F/T sensor and the camera
    before the arm (so nothing touches the arm when one is absent) and closing what it opened:
    a library of the `fr3` extra absent, a sensor or camera not at its port or serial,
    pylibfranka's host unreachable or without FCI, a real-time kernel missing under
    `realtime: enforce`. Without `ft_sensor` the wrench reads zero; without `camera` the
    robot has no cameras."""
    if cell.backend != "fr3" or cell.robot.host is None:
        raise ValueError(f"cell {cell.cell}: open_robot needs backend fr3 and a robot.host")
    config = loop_config(cell, **overrides)
    opened: list[WrenchSensor | WristCamera] = []
    try:
        ft = None if cell.ft_sensor is None else open_ft_sensor(cell)
        if ft is not None:
            opened.append(ft)
        cameras = {} if cell.camera is None else {WRIST: open_camera(cell)}
        opened.extend(cameras.values())
        return _start_arm(cell, config, ft, cameras)
    except BaseException:
        for device in opened:
            device.close()
        raise


def _start_arm(
    cell: CellFile,
    config: LoopConfig,
    ft: WrenchSensor | None,
    cameras: dict[str, WristCamera],
) -> FR3Robot:
    assert cell.robot.host is not None
    franka = require("pylibfranka", "the FR3 arm")
    host = cell.robot.host
    mode = franka.RealtimeConfig.kEnforce
    if cell.robot.realtime == "ignore":
        mode = franka.RealtimeConfig.kIgnore
    try:
        arm = franka.Robot(host, mode)
        hand = franka.Gripper(host)
    except franka.NetworkException as exc:
        raise DeviceUnavailable(f"the FR3 at {host}: {cell.robot.unreachable(str(exc))}") from exc
    except franka.RealtimeException as exc:
        raise DeviceUnavailable(f"the FR3 at {host}: {exc}") from exc
    p = cell.robot.payload
    if p.mass > 0:
        arm.set_load(p.mass, list(p.com), [0.0] * 9)
    return FR3Robot(arm, hand, franka.Torques, ft=ft, cameras=cameras, config=config).start()


def standin_drive(cell: CellFile, *, realtime: bool = False) -> Callable[[SimRobot], Robot]:
    """What `build_cell(drive=...)` takes: the FR3 backend over the stand-in of the scene."""
    from fr3.standin import standin_robot

    if cell.backend != "fr3_standin":
        raise ValueError(f"cell {cell.cell}: backend {cell.backend}, not fr3_standin")
    config = loop_config(cell)

    def drive(sim: SimRobot) -> Robot:
        return standin_robot(sim, config, realtime=realtime)

    return drive
