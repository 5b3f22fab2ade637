"""The 4-DoF insert action mapped onto the hybrid controller (deployment = collection = env).

An action is (x, y, z, yaw) velocities in [-1, 1], scaled to `max_speed` and `max_yaw_rate`.
x, y and yaw move the impedance target; z moves the target in free space and, once contact has
been felt, becomes a force axis pressing with `insert_force * (1 - a_z) / 2` along -z
(a_z = +1 floats, a_z = -1 presses fully). One mapping for the Gymnasium env
(`sim.envs.insert_env`), the exploration policy and the learned insert, so data collected with
one is valid for the others.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from skills.insert import sink_damping
from skills.robot import CartesianCommand, Pose


class ActionScale(Protocol):
    """What scales an action: m/s and rad/s at |a| = 1."""

    @property
    def max_speed(self) -> float: ...

    @property
    def max_yaw_rate(self) -> float: ...


def move_target(
    target: Pose, action: np.ndarray, in_contact: bool, config: ActionScale, period: float
) -> Pose:
    """The impedance target after one period of `action` (z frozen once in force mode)."""
    a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
    v = a[:3] * config.max_speed * period
    if in_contact:
        v[2] = 0.0
    turn = Pose.from_xyz_rpy(np.zeros(3), (0.0, 0.0, a[3] * config.max_yaw_rate * period))
    return Pose(target.p + v, (turn @ Pose(np.zeros(3), target.q)).q)


def insert_command(
    target: Pose,
    action: np.ndarray,
    in_contact: bool,
    insert_force: float,
    press_speed: float | None = None,
) -> CartesianCommand:
    """The hybrid command: impedance to `target`, and z pressing along -z once in contact.
    `press_speed` (m/s) damps the press so that a part that drops in (a peg finding the hole)
    sinks at most that fast instead of hitting the bottom; None: the controller's damping."""
    if not in_contact:
        return CartesianCommand(target=target)
    a_z = float(np.clip(action[2], -1.0, 1.0))
    fz = -insert_force * (1.0 - a_z) / 2.0
    return CartesianCommand(
        target=target,
        force_axes=(2,),
        wrench=np.array([0.0, 0.0, fz, 0.0, 0.0, 0.0]),
        force_damping=sink_damping(insert_force, press_speed),
    )
