"""From a cell file (crux/cell_file.py's `CellFile`) to the FR3 backend: the loop's limits, the
arm over pylibfranka (`open_robot`), or the stand-in driving a simulated scene
(`standin_drive`, for `crux.sim_cell.build_cell(drive=...)`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from fr3.connection import DeviceUnavailable, require
from fr3.robot import CollisionBehavior, FR3Robot, LoopConfig

if TYPE_CHECKING:
    from crux.cell_file import CellFile
    from sim.sim_robot import SimRobot
    from skills.robot import Robot

# The TCP the backend's model has: fr3.xml's `tcp` site, the Franka Hand's, on the flange's z.
MODEL_TCP = (0.0, 0.0, 0.1034)


def loop_config(cell: CellFile, **overrides: Any) -> LoopConfig:
    """The cell's collision thresholds and torque rate in the loop's config (`overrides`:
    LoopConfig's other fields)."""
    r = cell.robot
    if not np.allclose(r.tcp.position, MODEL_TCP, atol=1e-6) or not np.allclose(
        r.tcp.quaternion, (1.0, 0.0, 0.0, 0.0), atol=1e-6
    ):
        raise ValueError(
            f"cell {cell.cell}: robot.tcp {r.tcp.position} differs from the Franka Hand's "
            f"{MODEL_TCP}, the only TCP the backend's model (sim/assets/fr3.xml) has"
        )
    c = r.collision
    collision = CollisionBehavior(
        tuple(c.lower_torque), tuple(c.upper_torque), tuple(c.lower_force), tuple(c.upper_force)
    )
    return replace(LoopConfig(collision=collision, torque_rate=r.torque_rate), **overrides)


def open_robot(cell: CellFile, **overrides: Any) -> FR3Robot:
    """The arm and hand at `robot.host` through pylibfranka, started (its loop's thread runs).

    Raises DeviceUnavailable naming the device and why, before touching the arm where it
    can: an F/T sensor or camera library absent (or their adapters, not written yet),
    pylibfranka absent, the host unreachable or without FCI, a real-time kernel missing
    under `realtime: enforce`."""
    if cell.backend != "fr3" or cell.robot.host is None:
        raise ValueError(f"cell {cell.cell}: open_robot needs backend fr3 and a robot.host")
    config = loop_config(cell, **overrides)
    if cell.ft_sensor is not None:
        require("bota_driver", f"the F/T sensor {cell.ft_sensor.serial}")
    if cell.camera is not None:
        require("pyrealsense2", f"the wrist camera {cell.camera.serial}")
    if cell.ft_sensor is not None or cell.camera is not None:
        raise DeviceUnavailable(
            "the Bota F/T and RealSense adapters are not written yet: leave ft_sensor and "
            "camera out of the cell to run the arm alone (wrench reads zero, no cameras)"
        )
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
    return FR3Robot(arm, hand, franka.Torques, config=config).start()


def standin_drive(cell: CellFile, *, realtime: bool = False) -> Callable[[SimRobot], Robot]:
    """What `build_cell(drive=...)` takes: the FR3 backend over the stand-in of the scene."""
    from fr3.standin import standin_robot

    if cell.backend != "fr3_standin":
        raise ValueError(f"cell {cell.cell}: backend {cell.backend}, not fr3_standin")
    config = loop_config(cell)

    def drive(sim: SimRobot) -> Robot:
        return standin_robot(sim, config, realtime=realtime)

    return drive
