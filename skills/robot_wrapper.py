"""A Robot that passes everything to the Robot it wraps: the base of the layers around a robot.

The safety envelope, the fault injectors and the demonstration recorder each change one or two
calls of the `Robot` protocol and pass the rest through; this is that pass-through, written
once. Attributes outside the protocol (the simulator's `ground_truth`, `close`) are looked up
on the wrapped robot too, so a stack of wrappers still looks like the cell underneath.
"""

from __future__ import annotations

from typing import Any

from skills.robot import CartesianCommand, RGBDFrame, Robot, RobotState


class RobotWrapper:
    """Pass every call to `inner`; subclasses override what they change."""

    def __init__(self, inner: Robot) -> None:
        self.inner = inner

    def __getattr__(self, name: str) -> Any:
        if name == "inner":  # not set yet (a copy being built): no recursion
            raise AttributeError(name)
        return getattr(self.inner, name)

    @property
    def period(self) -> float:
        return self.inner.period

    @property
    def cameras(self) -> tuple[str, ...]:
        return self.inner.cameras

    def state(self) -> RobotState:
        return self.inner.state()

    def command(self, cmd: CartesianCommand) -> None:
        self.inner.command(cmd)

    def gripper(self, width: float, force: float) -> None:
        self.inner.gripper(width, force)

    def capture(self, camera: str) -> RGBDFrame:
        return self.inner.capture(camera)

    def tare(self) -> None:
        self.inner.tare()

    def step(self) -> None:
        self.inner.step()
