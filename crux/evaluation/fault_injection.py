"""Fault injection in the simulated cell: what a task spec's `faults:` section asks for.

One `FaultInjector` per trial draws, from its seed, whether and when each fault fires, tracks
the phases (`start`; `transport`: the gripper holds the part; `insertion`: the held part is
near the target, from ground truth, which the sim side may read) and logs every injection as
a `RobotEvent` (source "faults"). It wraps the robot twice:

- `below` (under the safety envelope, like a faulty sensor or a disturbed cell): F/T spikes,
  bias drift and dropouts (NaN or stale readings) on `state().wrench`; empty camera frames
  from `capture`; the part slipping in the hand (its free joint jumps in the hand's x-z
  plane); the target pushed aside (its body moves horizontally);
- `above` (over the envelope, like a policy gone wrong): one Cartesian command replaced by a
  broken one (NaN target, a 1e9 N press, a target 10 m away), which the envelope must refuse.

Perception faults (dropouts, outliers) are applied by `crux.evaluation.perception_faults`,
which logs through `log`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import mujoco
import numpy as np
from numpy.typing import NDArray

from crux.evaluation.fault_models import (
    BadAction,
    CameraDropout,
    Fault,
    FTBiasDrift,
    FTDropout,
    FTSpike,
    PerceptionFault,
    Slip,
    TargetPush,
    TimedFault,
)
from sim.sim_robot import SimRobot
from skills.robot import CartesianCommand, Pose, RGBDFrame, Robot, RobotState
from skills.robot_wrapper import RobotWrapper
from skills.safety import RobotEvent

HUGE_FORCE = 1e9  # N, the `huge_force` bad action
FAR = 10.0  # m, the `far_target` bad action


def _unit(rng: np.random.Generator) -> NDArray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


@dataclass
class Scheduled:
    """One timed fault of this trial with its draws."""

    fault: TimedFault
    fires: bool  # drawn from `probability`
    delay: float  # s after the phase began
    direction: NDArray  # unit vector (spikes, drift, slip and push directions)
    size: float  # slip / push offset, m
    started: float | None = None  # when its phase began
    fired_at: float | None = None
    stale: NDArray | None = None  # the reading a stale dropout repeats
    pending: bool = False  # a bad action waiting for the next command

    def active(self, t: float, duration: float) -> bool:
        return self.fired_at is not None and self.fired_at <= t < self.fired_at + duration


class FaultInjector:
    """The faults of one trial in one simulated cell (see module docstring)."""

    def __init__(self, sim: SimRobot, faults: Sequence[Fault], seed: int) -> None:
        if sim.scene is None:
            raise ValueError("fault injection needs a simulated scene")
        self.sim = sim
        self.events: list[RobotEvent] = []
        rng = np.random.default_rng(seed)
        self.perception_seed = int(rng.integers(2**31))
        self.perception: list[PerceptionFault] = [
            f for f in faults if isinstance(f, PerceptionFault) and not isinstance(f, CameraDropout)
        ]
        self.camera = [f for f in faults if isinstance(f, CameraDropout)]
        self._camera_rng = np.random.default_rng(rng.integers(2**31))
        self._camera_hits = [0] * len(self.camera)
        self.timed = [
            Scheduled(
                f,
                bool(rng.random() < f.probability),
                float(rng.uniform(*f.delay)),
                _unit(rng),
                float(rng.uniform(*f.offset_mm)) * 1e-3
                if isinstance(f, Slip | TargetPush)
                else 0.0,
            )
            for f in faults
            if isinstance(f, TimedFault)
        ]
        scene = sim.scene
        m = sim.model
        self._pick, self._target = scene.pick_object, scene.target_object
        self._pick_qadr = int(m.jnt_qposadr[m.body(self._pick).jntadr[0]])
        self._target_body = m.body(self._target).id
        self._hand = m.body("hand").id
        self.below = FaultySensors(self)
        self._tared = np.zeros(3)  # drift removed by the last tare, as on a real sensor

    def above(self, robot: Robot) -> FaultyCommands:
        """The wrapper over the envelope (bad actions)."""
        return FaultyCommands(self, robot)

    def log(self, kind: str, detail: str) -> None:
        self.events.append(RobotEvent(self.sim.state().time, "faults", kind, detail))

    # ---- called by the wrappers ------------------------------------------------------------
    def before_step(self) -> None:
        """Apply the disturbances that are due (they act from this period's physics on)."""
        t = self.sim.state().time
        for s in self.timed:
            if not self._due(s, t):
                continue
            if isinstance(s.fault, Slip):
                self._slip(s, t)
            elif isinstance(s.fault, TargetPush):
                self._push(s, t)

    def after_step(self) -> None:
        """Track phases; fire the sensor faults and bad actions that are due."""
        state = self.sim.state()
        t = state.time
        distance = self._held_target_distance()
        for s in self.timed:
            f = s.fault
            if s.started is None and (
                f.phase == "start"
                or (f.phase == "transport" and state.gripper_grasping)
                or (f.phase == "insertion" and distance < f.near_mm * 1e-3)
            ):
                s.started = t
            if isinstance(f, Slip | TargetPush) or not self._due(s, t):
                continue
            s.fired_at = t
            if isinstance(f, FTSpike):
                self.log(f.type, f"{f.force:g} N for {f.duration:g} s, direction {_r(s.direction)}")
            elif isinstance(f, FTBiasDrift):
                self.log(
                    f.type, f"{f.rate:g} N/s for {f.duration:g} s, direction {_r(s.direction)}"
                )
            elif isinstance(f, FTDropout):
                s.stale = state.wrench.copy()
                self.log(f.type, f"{f.mode} readings for {f.duration:g} s")
            elif isinstance(f, BadAction):
                s.pending = True

    def _due(self, s: Scheduled, t: float) -> bool:
        return s.fires and s.fired_at is None and s.started is not None and t >= s.started + s.delay

    def _held_target_distance(self) -> float:
        truth = self.sim.ground_truth
        return float(
            np.linalg.norm(truth.object_pose(self._pick).p - truth.object_pose(self._target).p)
        )

    def _slip(self, s: Scheduled, t: float) -> None:
        if not self.sim.state().gripper_grasping:
            return  # nothing in the hand (any more): wait for the next grasp
        s.fired_at = t
        d = self.sim.data
        R = d.xmat[self._hand].reshape(3, 3)
        local = np.array([s.direction[0], 0.0, s.direction[2]])  # in the pads' plane
        local /= max(np.linalg.norm(local), 1e-9)
        shift = R @ local * s.size
        d.qpos[self._pick_qadr : self._pick_qadr + 3] += shift
        self.log("slip", f"held part moved {s.size * 1e3:.1f} mm by {_r(shift * 1e3)} mm")

    def _push(self, s: Scheduled, t: float) -> None:
        s.fired_at = t
        m = self.sim.model
        horizontal = np.array([s.direction[0], s.direction[1], 0.0])
        horizontal /= max(np.linalg.norm(horizontal), 1e-9)
        shift = horizontal * s.size
        m.body_pos[self._target_body] += shift
        mujoco.mj_forward(m, self.sim.data)
        self.log(
            "target_push", f"{self._target} moved {s.size * 1e3:.1f} mm by {_r(shift * 1e3)} mm"
        )

    def drift(self, t: float) -> NDArray:
        """The bias the drift faults have added by time `t` (N, base frame)."""
        out = np.zeros(3)
        for s in self.timed:
            f = s.fault
            if isinstance(f, FTBiasDrift) and s.fired_at is not None:
                out += f.rate * min(t - s.fired_at, f.duration) * s.direction
        return out

    def tare(self) -> None:
        self._tared = self.drift(self.sim.state().time)

    def wrench(self, state: RobotState) -> NDArray:
        """The F/T reading with the active sensor faults applied."""
        w = state.wrench.copy()
        t = state.time
        w[:3] += self.drift(t) - self._tared
        for s in self.timed:
            f = s.fault
            if s.fired_at is None:
                continue
            if isinstance(f, FTSpike) and s.active(t, f.duration):
                w[:3] += f.force * s.direction
            elif isinstance(f, FTDropout) and s.active(t, f.duration):
                assert s.stale is not None  # the reading when it fired
                w = np.full(6, np.nan) if f.mode == "nan" else s.stale.copy()
        return w

    def frame(self, frame: RGBDFrame, camera: str) -> RGBDFrame:
        """The captured frame, or an empty one when a camera dropout hits this capture."""
        for i, f in enumerate(self.camera):
            if self._camera_hits[i] < f.count and self._camera_rng.random() < f.probability:
                self._camera_hits[i] += 1
                self.log(f.type, f"{camera} frame at t={frame.time:.3f} s arrived empty")
                return replace(
                    frame, rgb=np.zeros_like(frame.rgb), depth=np.zeros_like(frame.depth)
                )
        return frame

    def corrupt(self, cmd: CartesianCommand) -> CartesianCommand:
        """`cmd`, or its broken replacement when a bad action is pending."""
        for s in self.timed:
            f = s.fault
            if not (isinstance(f, BadAction) and s.pending):
                continue
            s.pending = False
            if f.mode == "nan":
                bad = CartesianCommand(target=Pose(np.full(3, np.nan), cmd.target.q))
            elif f.mode == "huge_force":
                bad = CartesianCommand(
                    target=cmd.target,
                    force_axes=(2,),
                    wrench=np.array([0, 0, -HUGE_FORCE, 0, 0, 0]),
                )
            else:
                bad = CartesianCommand(target=Pose(cmd.target.p + [FAR, 0.0, 0.0], cmd.target.q))
            self.log(f.type, f"{f.mode}: command replaced (target {_r(bad.target.p)} m)")
            return bad
        return cmd


def _r(v: NDArray) -> list[float]:
    return np.round(np.asarray(v, dtype=float), 3).tolist()


class FaultySensors(RobotWrapper):
    """The simulated robot with the injector's sensor faults and disturbances."""

    def __init__(self, injector: FaultInjector) -> None:
        super().__init__(injector.sim)
        self.injector = injector

    def state(self) -> RobotState:
        state = self.inner.state()
        return replace(state, wrench=self.injector.wrench(state))

    def capture(self, camera: str) -> RGBDFrame:
        return self.injector.frame(self.inner.capture(camera), camera)

    def tare(self) -> None:
        self.inner.tare()
        self.injector.tare()

    def step(self) -> None:
        self.injector.before_step()
        self.inner.step()
        self.injector.after_step()


class FaultyCommands(RobotWrapper):
    """The robot (the envelope) with the injector's bad actions on its commands."""

    def __init__(self, injector: FaultInjector, inner: Robot) -> None:
        super().__init__(inner)
        self.injector = injector

    def command(self, cmd: CartesianCommand) -> None:
        self.inner.command(self.injector.corrupt(cmd))
