"""The safety envelope: limits enforced in the Robot layer, below every skill.

`SafeRobot` wraps any `Robot` (the simulated cell, a real arm) and implements the protocol
itself, so whatever a skill or a learned policy commands passes through it:

- a command is refused when it is not finite, asks for more force or torque than the limits,
  a target outside the workspace box or an absurd stiffness;
- after every control period the state is checked: contact force and torque at the TCP (a
  reading that is not finite counts as a violation: the sensor cannot be trusted), TCP inside
  the workspace box, every joint at least `joint_margin` inside its range, TCP speed and
  acceleration;
- a watchdog holds the current pose when no Cartesian command came for `watchdog_periods`
  periods (the commanding process hung); the next command resumes.

A violation latches a `SafetyStop` (which limit, the value, the bound, the robot time), commands
a hold of the current pose and ignores every later command and gripper move; the runner sees
`stop`, halts the tree through its halt path and ends the run with outcome `safety_stop`. The
checks run once per control period (15 Hz): a force spike inside one period is seen at its end.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np
from numpy.typing import NDArray
from pydantic import BeforeValidator, Field, model_validator

from skills import hardware as hw
from skills.robot import CartesianCommand, Resettable, Robot, RobotState
from skills.robot_wrapper import RobotWrapper
from skills.user_model import UserModel


def _not_a_bool(value: object) -> object:
    """YAML reads `yes`, `on`, `true` as booleans, which pydantic would take as 1.0: a limit
    written that way is a mistake, never a number."""
    if isinstance(value, bool):
        raise ValueError(f"a boolean ({str(value).lower()}) is not a number; write the value")
    return value


NotBool = BeforeValidator(_not_a_bool)


def _within(lo: float, hi: float) -> Any:
    """Finite, in (lo, hi]: NaN and inf fail whatever the model's config says."""
    return Field(gt=lo, le=hi, allow_inf_nan=False)


Force = Annotated[float, NotBool, _within(0.0, hw.MAX_FORCE)]
Torque = Annotated[float, NotBool, _within(0.0, hw.MAX_TORQUE)]
Speed = Annotated[float, NotBool, _within(0.0, hw.MAX_SPEED)]
AngularSpeed = Annotated[float, NotBool, _within(0.0, hw.MAX_ANGULAR_SPEED)]
Accel = Annotated[float, NotBool, _within(0.0, hw.MAX_ACCEL)]
Stiffness = Annotated[float, NotBool, _within(0.0, hw.MAX_STIFFNESS[0])]
AngularStiffness = Annotated[float, NotBool, _within(0.0, hw.MAX_STIFFNESS[1])]
Margin = Annotated[
    float, NotBool, Field(ge=hw.MIN_JOINT_MARGIN, le=hw.MAX_JOINT_MARGIN, allow_inf_nan=False)
]
Periods = Annotated[int, NotBool, Field(ge=1, le=hw.MAX_WATCHDOG_PERIODS)]
_LO, _HI = hw.WORKSPACE_MIN, hw.WORKSPACE_MAX  # each axis its own alias: mypy reads them
X = Annotated[float, NotBool, Field(ge=_LO[0], le=_HI[0], allow_inf_nan=False)]
Y = Annotated[float, NotBool, Field(ge=_LO[1], le=_HI[1], allow_inf_nan=False)]
Z = Annotated[float, NotBool, Field(ge=_LO[2], le=_HI[2], allow_inf_nan=False)]
Point = tuple[X, Y, Z]


class Workspace(UserModel):
    """An axis-aligned box in the robot base frame (m) the TCP and every target stay inside;
    never beyond the box around the FR3's reach (`skills.hardware`)."""

    min: Point = (0.15, -0.5, -0.01)
    max: Point = (0.85, 0.5, 0.8)

    @model_validator(mode="after")
    def _ordered(self) -> Workspace:
        if any(lo >= hi for lo, hi in zip(self.min, self.max, strict=True)):
            raise ValueError(f"workspace min {list(self.min)} must be below max {list(self.max)}")
        return self


class SafetyLimits(UserModel):
    """The envelope of one task (task spec section `safety:`); defaults suit the FR3 cell.

    Every field is finite and bounded by the FR3's own limits (`skills.hardware`), so no
    spec can switch a check off: not with inf or NaN, a huge box, a zero margin or `yes`.
    The fields refuse booleans and non-finite values themselves (not only through
    `UserModel`): the envelope's bounds must not hang on a shared base.
    """

    max_force: Force = Field(150.0, description="N at the TCP, measured or asked")
    max_torque: Torque = Field(15.0, description="Nm at the TCP")
    workspace: Workspace = Field(default_factory=Workspace)
    joint_margin: Margin = Field(0.05, description="rad kept from each limit")
    max_speed: Speed = Field(1.0, description="m/s of the TCP")
    max_angular_speed: AngularSpeed = Field(2.5, description="rad/s of the TCP")
    max_accel: Accel = Field(5.0, description="m/s^2 of the TCP, per period")
    max_stiffness: tuple[Stiffness, AngularStiffness] = Field(
        (5000.0, 300.0), description="commanded stiffness: N/m, Nm/rad"
    )
    watchdog_periods: Periods = Field(15, description="periods without a command")


# What "tighter" means per field: a smaller maximum, a wider margin, a box inside the box.
_UPPER = ("max_force", "max_torque", "max_speed", "max_angular_speed", "max_accel",
          "watchdog_periods")  # fmt: skip


def loosened(own: SafetyLimits, new: SafetyLimits) -> list[tuple[tuple[str | int, ...], str]]:
    """Where `new` allows more than `own` (a variant against its task): (location, why)."""
    found: list[tuple[tuple[str | int, ...], str]] = []
    for name in _UPPER:
        mine, theirs = getattr(own, name), getattr(new, name)
        if theirs > mine:
            found.append(((name,), f"{theirs:g} is above the task's {mine:g}"))
    for i, unit in enumerate(("N/m", "Nm/rad")):
        mine, theirs = own.max_stiffness[i], new.max_stiffness[i]
        if theirs > mine:
            found.append((("max_stiffness", i), f"{theirs:g} {unit} is above the task's {mine:g}"))
    if new.joint_margin < own.joint_margin:
        detail = f"{new.joint_margin:g} rad is below the task's {own.joint_margin:g}"
        found.append((("joint_margin",), detail))
    for i, axis in enumerate("xyz"):
        lo, hi = own.workspace.min[i], own.workspace.max[i]
        if new.workspace.min[i] < lo:
            detail = f"{axis} {new.workspace.min[i]:g} m is outside the task's box (min {lo:g})"
            found.append((("workspace", "min", i), detail))
        if new.workspace.max[i] > hi:
            detail = f"{axis} {new.workspace.max[i]:g} m is outside the task's box (max {hi:g})"
            found.append((("workspace", "max", i), detail))
    return found


@dataclass(frozen=True)
class SafetyStop:
    """Why the envelope stopped the robot: `value` broke `bound` on limit `limit` at `time`."""

    limit: str
    value: float
    bound: float
    time: float
    detail: str

    def describe(self) -> str:
        return f"safety stop at t={self.time:.3f} s: {self.limit}: {self.detail}"

    def as_dict(self) -> dict[str, Any]:
        return {
            "limit": self.limit,
            "value": _finite(self.value),
            "bound": self.bound,
            "time": round(self.time, 4),
            "detail": self.detail,
        }


@dataclass(frozen=True)
class RobotEvent:
    """Something a Robot wrapper did that the trace should show (a hold, a stop, a fault)."""

    time: float
    source: str  # "safety", "faults"
    kind: str
    detail: str


def _finite(v: float) -> float | str:
    return round(float(v), 6) if np.isfinite(v) else str(v)


def layers(robot: object) -> Iterator[object]:
    """The robot and every robot it wraps (wrappers keep theirs in `inner`), outermost first."""
    while robot is not None:
        yield robot
        robot = getattr(robot, "inner", None)


def envelope_of(robot: object) -> SafeRobot | None:
    """The `SafeRobot` among a robot's layers, if any."""
    return next((r for r in layers(robot) if isinstance(r, SafeRobot)), None)


def check_command(limits: SafetyLimits, cmd: CartesianCommand, time: float) -> SafetyStop | None:
    """The first limit a command breaks, or None."""
    parts = {
        "target": np.r_[cmd.target.p, cmd.target.q],
        "wrench": cmd.wrench,
        "stiffness": cmd.stiffness,
        "task_frame": np.r_[cmd.task_frame.p, cmd.task_frame.q],
    }
    if cmd.damping is not None:
        parts["damping"] = np.asarray(cmd.damping, dtype=float)
    for name, values in parts.items():
        if not np.all(np.isfinite(values)):
            return SafetyStop("command_not_finite", np.nan, 0.0, time, f"{name} {values.tolist()}")
    axes = list(cmd.force_axes)
    asked = np.zeros(6)
    asked[axes] = cmd.wrench[axes]
    force, torque = float(np.linalg.norm(asked[:3])), float(np.linalg.norm(asked[3:]))
    if force > limits.max_force:
        detail = f"commanded {force:.4g} N > {limits.max_force:g} N"
        return SafetyStop("command_force", force, limits.max_force, time, detail)
    if torque > limits.max_torque:
        detail = f"commanded {torque:.4g} Nm > {limits.max_torque:g} Nm"
        return SafetyStop("command_torque", torque, limits.max_torque, time, detail)
    outside = _outside(limits.workspace, cmd.target.p)
    if outside is not None:
        value, bound, text = outside
        return SafetyStop("command_workspace", value, bound, time, f"target {text}")
    for part, cap, unit in ((slice(0, 3), 0, "N/m"), (slice(3, 6), 1, "Nm/rad")):
        k = float(np.max(cmd.stiffness[part]))
        bound = limits.max_stiffness[cap]
        if k > bound:
            detail = f"commanded {k:.4g} {unit} > {bound:g} {unit}"
            return SafetyStop("command_stiffness", k, bound, time, detail)
    return None


def check_state(
    limits: SafetyLimits,
    state: RobotState,
    previous: RobotState | None,
    joint_range: NDArray | None,
) -> SafetyStop | None:
    """The first limit the robot's state breaks, or None; `previous` is one period earlier
    (for the acceleration), `joint_range` the (7, 2) joint limits (None: not checked)."""
    t = state.time
    w = state.wrench
    if not np.all(np.isfinite(w)):
        return SafetyStop("sensor_not_finite", np.nan, 0.0, t, f"F/T reading {w.tolist()}")
    force, torque = float(np.linalg.norm(w[:3])), float(np.linalg.norm(w[3:]))
    if force > limits.max_force:
        detail = f"contact force {force:.4g} N > {limits.max_force:g} N"
        return SafetyStop("force", force, limits.max_force, t, detail)
    if torque > limits.max_torque:
        detail = f"contact torque {torque:.4g} Nm > {limits.max_torque:g} Nm"
        return SafetyStop("torque", torque, limits.max_torque, t, detail)
    outside = _outside(limits.workspace, state.ee_pose.p)
    if outside is not None:
        value, bound, text = outside
        return SafetyStop("workspace", value, bound, t, f"TCP {text}")
    if joint_range is not None:
        room = np.minimum(state.q - joint_range[:, 0], joint_range[:, 1] - state.q)
        j = int(np.argmin(room))
        if room[j] < limits.joint_margin:
            detail = (
                f"joint {j + 1} at {state.q[j]:.4f} rad is {room[j]:.4f} rad from its limit "
                f"< margin {limits.joint_margin:g} rad"
            )
            return SafetyStop("joint_margin", float(room[j]), limits.joint_margin, t, detail)
    speed = float(np.linalg.norm(state.ee_twist[:3]))
    if speed > limits.max_speed:
        detail = f"TCP speed {speed:.4g} m/s > {limits.max_speed:g} m/s"
        return SafetyStop("speed", speed, limits.max_speed, t, detail)
    spin = float(np.linalg.norm(state.ee_twist[3:]))
    if spin > limits.max_angular_speed:
        detail = f"TCP angular speed {spin:.4g} rad/s > {limits.max_angular_speed:g} rad/s"
        return SafetyStop("angular_speed", spin, limits.max_angular_speed, t, detail)
    if previous is not None and state.time > previous.time:
        accel = float(
            np.linalg.norm(state.ee_twist[:3] - previous.ee_twist[:3])
            / (state.time - previous.time)
        )
        if accel > limits.max_accel:
            detail = f"TCP acceleration {accel:.4g} m/s^2 > {limits.max_accel:g} m/s^2"
            return SafetyStop("accel", accel, limits.max_accel, t, detail)
    return None


def _outside(box: Workspace, p: NDArray) -> tuple[float, float, str] | None:
    """(coordinate, box edge, text) of the axis furthest outside the box, or None inside."""
    lo, hi = np.asarray(box.min), np.asarray(box.max)
    below, above = lo - p, p - hi
    worst = np.maximum(below, above)
    a = int(np.argmax(worst))
    if worst[a] <= 0.0:
        return None
    axis = "xyz"[a]
    if below[a] > 0:
        return float(p[a]), float(lo[a]), f"{axis} = {p[a]:.4g} m < workspace min {lo[a]:g} m"
    return float(p[a]), float(hi[a]), f"{axis} = {p[a]:.4g} m > workspace max {hi[a]:g} m"


class SafeRobot(RobotWrapper):
    """A `Robot` that enforces `limits` on the robot it wraps (see module docstring)."""

    def __init__(
        self, inner: Robot, limits: SafetyLimits, joint_range: NDArray | None = None
    ) -> None:
        super().__init__(inner)
        self.limits = limits
        self.joint_range = None if joint_range is None else np.asarray(joint_range, dtype=float)
        self.stop: SafetyStop | None = None
        self.events: list[RobotEvent] = []
        self.holding = False  # the watchdog holds the pose
        self._idle = 0  # periods since the last Cartesian command
        self._previous: RobotState | None = None

    def command(self, cmd: CartesianCommand) -> None:
        """Pass `cmd` on if it is within the limits; otherwise stop (hold the pose)."""
        if self.stop is not None:
            return
        violation = check_command(self.limits, cmd, self.inner.state().time)
        if violation is not None:
            self._trip(violation)
            return
        self._idle = 0
        if self.holding:
            self.holding = False
            self._event("watchdog_resume", "a fresh command arrived")
        self.inner.command(cmd)

    def gripper(self, width: float, force: float) -> None:
        if self.stop is None:
            self.inner.gripper(width, force)

    def reset(self, seed: int | None = None) -> None:
        """A new episode of the simulated cell (`crux collect` between episodes): the wrapped
        robot back at home, then the envelope re-armed, since a stop latched on the old
        episode's state went with it. A robot without `reset` (a real arm) raises."""
        if not isinstance(self.inner, Resettable):
            raise TypeError(f"{type(self.inner).__name__} has no reset: it starts no new episodes")
        self.inner.reset(seed)
        self.stop, self.holding, self._idle, self._previous = None, False, 0, None

    def step(self) -> None:
        """One period of the wrapped robot, then the state checks and the watchdog."""
        self.inner.step()
        state = self.inner.state()
        previous, self._previous = self._previous, state
        if self.stop is not None:
            return
        # a hardware backend's own stop (fr3/robot.py: a missed cycle, a reflex, a signal)
        fault = getattr(self.inner, "fault", None)
        violation = (
            fault
            if isinstance(fault, SafetyStop)
            else check_state(self.limits, state, previous, self.joint_range)
        )
        if violation is not None:
            self._trip(violation)
            return
        self._idle += 1
        if self._idle >= self.limits.watchdog_periods and not self.holding:
            self.holding = True
            self.inner.command(CartesianCommand.hold(state))
            self._event("watchdog_hold", f"no command for {self._idle} periods: holding the pose")

    def _trip(self, violation: SafetyStop) -> None:
        self.stop = violation
        self.inner.command(CartesianCommand.hold(self.inner.state()))
        self._event("stop", f"{violation.limit}: {violation.detail}")

    def _event(self, kind: str, detail: str) -> None:
        self.events.append(RobotEvent(self.inner.state().time, "safety", kind, detail))
