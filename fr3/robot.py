"""`FR3Robot`: the Franka Research 3 behind the `Robot` protocol, a 1 kHz torque loop below it.

The 15 Hz tree and the 1 kHz loop meet in two references, each swapped whole (a Python
assignment is atomic): the tree's latest command (`_goal`) and the loop's latest snapshot
(`_snap`). Every cycle the loop reads the arm (`readOnce`), computes the model terms
(pinocchio, fr3/model.py) and the law (control/impedance.py's `impedance_torques`; the
simulated cell hands MuJoCo its linear form, `linearise`, re-taken every 2 mm / 0.02 rad, so
the two agree to 1e-9 where it is taken and within 1 mm of tracking between), limits the
torque rate as libfranka's `limit_rate` does, and writes the torques (`writeOnce`). Gravity
is left out: the FR3 compensates its own (so does the stand-in plant, through MuJoCo's
gravcomp, as the simulated cell does).

Where the loop runs. On the robot, `start()` runs it in a thread: pylibfranka's readOnce
waits for the robot's 1 kHz packet in C++ with the GIL released (against franka-sim a main
thread kept 48 % of its idle speed while the loop ran), so the loop is paced by the robot's
clock; the tree's thread holds the GIL at most `sys.setswitchinterval` (0.2 ms while the loop
runs, 5 ms by default) at a time between bytecodes, and the loop's own work is ~0.35 ms
(pinocchio terms 0.14 ms, the law the rest). Chosen over a separate process because the
thread shares the tree's state without a shared-memory protocol, and measured (bench/
fr3_loop.py; the numbers in bench/RESULTS.md, "The real cell"): against franka-sim on a shared
2-core VM without a real-time kernel the median period is 1.00 ms with the tree's thread idle
or busy (numpy, Python, a render at 15 Hz), and the tail is as long either way: the machine's,
not the GIL's. That VM's tail is over the 1.5 ms missed-cycle bound, so only a robot on a
PREEMPT_RT kernel, the loop's core isolated, shows the thread holds there. A process would
still take a long C call that holds the GIL (an inference) off the loop. With the stand-in in
lock-step (`lockstep=True`), `step()` runs the period's cycles on the caller's thread, so a
seed gives the same trial; the cycle, law, rate limit and checks are the same code.

Stops, each latched as `fault` (a `SafetyStop` the envelope in skills/safety.py adopts, so the
run ends `safety_stop` through the tree's halt path): a readOnce reporting more than
`max_cycle_s` since the last one (a missed cycle), a loop that has not produced a state for
`stale_after_s` of wall time (a stale state), an exception from the connection (libfranka's
reflexes and its own communication checks arrive as ControlException), SIGINT or SIGTERM, an
F/T reading its reader cannot vouch for (NaN: stale, or flagged by the sensor; fr3/bota.py).
A stop holds the pose the arm has when it is seen, decelerates for `stop_hold_s`, then calls
the arm's `stop()`; the gripper is never commanded by a stop (what it holds stays held).

While the tree is paused (`crux run --break`: `pause_hold_s` of wall time since the last
`step()` ended) the loop holds the current pose, the same hold as the envelope's watchdog
(`CartesianCommand.hold`); the next `step()` or command resumes the tree's command.
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from control.impedance import ControllerConfig, Setpoint, impedance_torques, pose_error
from fr3.connection import ActiveControl, Arm, Hand, WrenchSensor, WristCamera
from fr3.model import Fr3Model, in_flange
from skills import hardware as hw
from skills.robot import CartesianCommand, Pose, RGBDFrame, RobotState
from skills.safety import SafetyStop

CYCLE_S = 0.001  # the FR3's control period
TAU_MAX = np.array(hw.TAU_MAX)
SWITCH_INTERVAL_S = 2e-4  # the GIL hand-over the loop thread waits for at most
LATE_S = 0.0015  # a period this long: a packet was missed (LoopConfig.max_cycle_s' default)
RATE_MARGIN = 0.99  # of the torque rate: the robot checks the same bound on its side
STATS_CYCLES = 600_000  # the loop statistics' window: the last 10 minutes of cycles
# a command whose target moved at least this far from the last one (m, rad) moves the reference
MOVED = (1e-4, 1e-3)
# LoopStats' tracking error, by what the reference did: each cycle is one of these
TRACKING = ("tracking_moving_mm", "tracking_still_mm", "tracking_force_mm")
MOVING, STILL, FORCE = range(3)


def limit_rate(
    tau: NDArray, reported: NDArray, sent: NDArray | None, step: float, lost: bool
) -> NDArray:
    """libfranka's limitRate for torques, made safe against a late command: `tau` moved at
    most `step` from the torque the robot reports it applied (`reported`, as limitRate does)
    and from the last one written (`sent`), the midpoint where those two are further apart;
    right after a lost cycle, `reported` itself. A command that answers its cycle late may
    be applied without becoming the reference the robot checks the next one against, which
    then lags both (franka-sim read 1980 Nm/s and raised controller_torque_discontinuity);
    on a robot that keeps time the two are the same torque and this is limitRate."""
    if lost:
        return reported.copy()
    own = reported if sent is None else sent
    lo, hi = np.maximum(reported, own) - step, np.minimum(reported, own) + step
    return np.where(lo <= hi, np.clip(tau, lo, hi), (reported + own) / 2)


@dataclass(frozen=True)
class CollisionBehavior:
    """libfranka's setCollisionBehavior: external torque or force above `lower_*` is
    reported, above `upper_*` the arm stops itself (a reflex). Defaults (a cell file's too,
    crux/cell_file.py): upper at the hardware's torque limits (a reflex any higher would check
    nothing) and 100 N at the TCP, as libfranka's force-control example (its default 20 Nm
    tripped on joint 2 while the Lego brick was pressed home: 21.9 Nm, stand-in seed 0)."""

    lower_torque: tuple[float, ...] = (20.0, 20.0, 18.0, 18.0, 10.0, 10.0, 10.0)  # Nm
    upper_torque: tuple[float, ...] = hw.TAU_MAX  # Nm
    lower_force: tuple[float, ...] = (20.0, 20.0, 20.0, 15.0, 15.0, 15.0)  # N, Nm
    upper_force: tuple[float, ...] = (100.0,) * 3 + (hw.MAX_TORQUE,) * 3  # N, Nm


@dataclass(frozen=True)
class LoopConfig:
    """The 1 kHz loop's limits (a cell file's `robot` section sets them)."""

    controller: ControllerConfig = field(default_factory=ControllerConfig)
    collision: CollisionBehavior = field(default_factory=CollisionBehavior)
    torque_rate: float = 1000.0  # Nm/s per joint: libfranka's kMaxTorqueRate (limit_rate)
    max_cycle_s: float = LATE_S  # a readOnce reporting more since the last: a missed cycle
    stale_after_s: float = 0.1  # wall time without a fresh state: the loop is stuck
    # wall time between two step()s that is a pause (a breakpoint), not a slow tick: hold
    pause_hold_s: float = 0.5
    stop_hold_s: float = 0.2  # robot time the stop's hold decelerates before arm.stop()
    gripper_speed: float = 0.05  # m/s
    handle_signals: bool = True  # SIGINT/SIGTERM stop the arm (main thread only)


@dataclass
class _Snapshot:
    """The loop's latest reading, consistent with itself."""

    time: float
    q: NDArray
    dq: NDArray
    tcp: Pose
    twist: NDArray


class LoopStats:
    """Per-cycle wall-clock period and compute time, and the TCP's translation tracking error,
    over the last STATS_CYCLES cycles.

    The error is the one the law acts on that cycle: the tree's latest target minus the TCP
    (forward kinematics of the q read that cycle), force axes removed, in mm. It is kept apart
    by what the reference did, because the three mean different things: `moving`, within a
    period of a command that moved the target (a move's 15 Hz reference: the compliant law
    lags it by design, about 2 v sqrt(Lambda / K) plus up to one period's step: 2 cm at a
    steady 0.1 m/s and 600 N/m, more at a move's peak speed; no slow arm); `still`, the
    target unchanged for a period (a move settling, its lag decaying, then a hold: its median
    is the accuracy to compare with a tolerance); `force`, a command with force axes (contact:
    the error on its impedance axes)."""

    def __init__(self) -> None:
        self._period = np.zeros(STATS_CYCLES)
        self._compute = np.zeros(STATS_CYCLES)
        self._error = np.zeros(STATS_CYCLES)
        self._kind = np.zeros(STATS_CYCLES, dtype=np.int8)
        self.reset()

    def reset(self) -> None:
        """Count from now."""
        self.cycles = 0
        self._last: int | None = None

    def record(self, t_read: int, t_written: int, error: float, kind: int) -> None:
        """One cycle; `kind`: MOVING, STILL or FORCE (see the class docstring)."""
        i = self.cycles % STATS_CYCLES
        self._period[i] = np.nan if self._last is None else (t_read - self._last) * 1e-9
        self._compute[i] = (t_written - t_read) * 1e-9
        self._error[i] = error
        self._kind[i] = kind
        self._last = t_read
        self.cycles += 1

    def summary(self) -> dict[str, Any]:
        """p50/p99/max of the period and compute time (ms) and of the tracking error (mm) per
        TRACKING kind (NaN where no cycle was of it), and how many periods were later than
        LATE_S."""
        n = min(self.cycles, STATS_CYCLES)

        def pcts(a: NDArray, scale: float) -> dict[str, float]:
            a = a[:n][np.isfinite(a[:n])]
            if a.size == 0:
                return {"p50": math.nan, "p99": math.nan, "max": math.nan}
            p50, p99 = np.percentile(a, [50, 99])
            return {
                "p50": round(float(p50) * scale, 4),
                "p99": round(float(p99) * scale, 4),
                "max": round(float(a.max()) * scale, 4),
            }

        periods = self._period[:n]
        return {
            "cycles": self.cycles,
            "late": int(np.sum(periods[np.isfinite(periods)] > LATE_S)),
            "period_ms": pcts(self._period, 1e3),
            "compute_ms": pcts(self._compute, 1e3),
            **{
                name: pcts(np.where(self._kind == kind, self._error, np.nan), 1e3)
                for kind, name in enumerate(TRACKING)
            },
        }


class FR3Robot:
    """The FR3 (or the stand-in plant) as a `Robot`; see the module docstring."""

    def __init__(
        self,
        arm: Arm,
        hand: Hand,
        make_torques: Callable[[list[float]], Any],
        *,
        ft: WrenchSensor | None = None,
        cameras: Mapping[str, WristCamera] | None = None,
        config: LoopConfig | None = None,
        rate_hz: float = 15.0,
        lockstep: bool = False,
    ) -> None:
        """`make_torques` builds the connection's torque command (pylibfranka.Torques); `ft`
        and `cameras` (by name) are the wrist devices, closed with the backend; `lockstep`:
        see the module docstring (the stand-in only: a robot's clock does not wait)."""
        self.arm, self.hand, self.ft = arm, hand, ft
        self._make_torques = make_torques
        self._cameras = dict(cameras or {})
        self.config = config or LoopConfig()
        self._period = 1.0 / rate_hz
        self._lockstep = lockstep
        self._model = Fr3Model()
        self._flange_in_tcp = in_flange("tcp").inv()
        self._gains = self.config.controller.gains()
        self.stats = LoopStats()
        self.fault: SafetyStop | None = None
        self.stop_error: str | None = None  # what arm.stop() raised at the end, if anything
        self.gripper_error: str | None = None  # what the hand last refused, if anything
        self._ctl: ActiveControl | None = None
        self._thread: threading.Thread | None = None
        self._running = False
        self._cond = threading.Condition()
        self._cycles = 0  # robot time in cycles
        self._k = 0  # periods stepped
        self._stop_at: int | None = None  # cycle at which the stop's hold ends in arm.stop()
        self._last_tick = time.monotonic()  # the tree's last step() ended then
        self._in_step = False
        self._old_handlers: dict[int, Any] = {}
        self._old_switch: float | None = None
        self._finger_width = float(hand.read_once().width)
        c = self.config.collision
        arm.set_collision_behavior(c.lower_torque, c.upper_torque, c.lower_force, c.upper_force)
        s = arm.read_once()
        q, dq = np.asarray(s.q, dtype=float), np.asarray(s.dq, dtype=float)
        terms = self._model.terms(q, dq, self._finger_width)
        self._snap = _Snapshot(0.0, q, dq, terms.tcp, terms.jacobian @ dq)
        self._goal = self._goal_of(CartesianCommand(target=terms.tcp))
        self._pause_goal: tuple[CartesianCommand, Setpoint] | None = None
        self._moved_at: int | None = None  # the cycle a command last moved the target
        self._guiding = False  # hand guiding: the law's output is zero (`guide`)

    # ---- lifecycle ---------------------------------------------------------------------------
    def start(self) -> FR3Robot:
        """Enter torque control (holding the pose read at connect); on the robot, the loop's
        thread starts. SIGINT/SIGTERM handlers go in when `handle_signals` and this is the
        main thread."""
        self._ctl = self.arm.start_torque_control()
        self._sent: NDArray | None = None  # the last torques written (`limit_rate`)
        self._running = True
        if self.config.handle_signals and threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old_handlers[sig] = signal.signal(sig, self._on_signal)
        if not self._lockstep:
            self._old_switch = sys.getswitchinterval()
            sys.setswitchinterval(SWITCH_INTERVAL_S)
            self._thread = threading.Thread(target=self._run, name="fr3-loop", daemon=True)
            self._thread.start()
        return self

    def close(self) -> None:
        """Stop the loop in the controlled way (hold, decelerate, arm.stop) if it still runs,
        put the signal handlers back, and close the wrist devices."""
        if self._running and self.fault is None:
            self._latch("closed", 0.0, 0.0, "the backend was closed")
        if self._lockstep:
            while self._running:
                self._cycle()
        elif self._thread is not None:
            self._thread.join(timeout=self.config.stop_hold_s + 1.0)
        for sig, old in self._old_handlers.items():
            signal.signal(sig, old)
        self._old_handlers.clear()
        if self._old_switch is not None:
            sys.setswitchinterval(self._old_switch)
            self._old_switch = None
        for device in (self.ft, *self._cameras.values()):
            if device is not None:
                device.close()

    # ---- Robot protocol ---------------------------------------------------------------------
    @property
    def period(self) -> float:
        return self._period

    @property
    def cameras(self) -> tuple[str, ...]:
        return tuple(self._cameras)

    def state(self) -> RobotState:
        snap, (cmd, _) = self._snap, self._goal
        hand = self.hand.read_once()
        return RobotState(
            time=snap.time,
            q=snap.q.copy(),
            dq=snap.dq.copy(),
            ee_pose=snap.tcp,
            ee_twist=snap.twist.copy(),
            wrench=np.zeros(6) if self.ft is None else self._wrench(self.ft, snap.tcp),
            gripper_width=float(hand.width),
            gripper_grasping=bool(hand.is_grasped),
            ctrl_error=pose_error(cmd.target, snap.tcp),
        )

    def command(self, cmd: CartesianCommand) -> None:
        if self.fault is None:
            self._guiding = False  # a command (a hold) ends hand guiding
            moved = self._goal[0].target.distance(cmd.target)
            if moved[0] >= MOVED[0] or moved[1] >= MOVED[1]:
                self._moved_at = self._cycles
            self._goal = self._goal_of(cmd)
            self._pause_goal = None  # the tree is back: the pause's hold ends

    def gripper(self, width: float, force: float) -> None:
        """Closing grasps with `force` (libfranka's grasp, any final width counts); opening
        moves. The hand's calls block until the fingers stop: on the robot they run on a
        thread of their own, with the stand-in they return at once."""
        width = float(np.clip(width, 0.0, 0.08))
        speed = self.config.gripper_speed
        closing = width < float(self.hand.read_once().width)

        def act() -> None:
            try:
                if closing:
                    self.hand.grasp(width, speed, force, 0.08, 0.08)
                else:
                    self.hand.move(width, speed)
            except Exception as exc:  # libfranka refuses a move while one runs, and says why
                self.gripper_error = f"{type(exc).__name__}: {exc}"

        if self._lockstep:
            act()
        else:
            threading.Thread(target=act, name="fr3-gripper", daemon=True).start()

    def capture(self, camera: str) -> RGBDFrame:
        if camera not in self._cameras:
            raise KeyError(f"no camera {camera!r}; this cell has {sorted(self._cameras)}")
        snap = self._snap
        return self._cameras[camera].capture(snap.tcp @ self._flange_in_tcp, snap.time)

    def tare(self) -> None:
        if self.ft is not None:
            self.ft.tare(self._snap.tcp @ self._flange_in_tcp)

    def _wrench(self, ft: WrenchSensor, tcp: Pose) -> NDArray:
        """The F/T reading at the state's pose; one it cannot vouch for (NaN) stops the arm,
        latched with the reader's reason (the envelope would stop on the NaN alone, as
        `sensor_not_finite`, without saying that the reading was stale or flagged)."""
        w = ft.wrench(tcp @ self._flange_in_tcp)
        if not np.all(np.isfinite(w)) and self.fault is None:
            self._latch(
                "sensor_not_finite", math.nan, 0.0, ft.problem or f"F/T reading {w.tolist()}"
            )
        return w

    def guide(self) -> None:
        """Hand guiding (`crux demo record --cell`): from the next cycle the law's output is
        zero, so the arm floats on its own gravity compensation (the stand-in plant's
        gravcomp) and the operator moves it; the torque rate limit, the collision thresholds
        and every stop stay. The next command (a hold), a stop or a pause (no `step()` for
        `pause_hold_s`: the pose is held) ends it."""
        if self.fault is None:
            self._guiding = True

    def step(self) -> None:
        """Until the robot clock reaches the next period boundary (66/67 cycles); after a
        pause, the next one from now (the robot's clock did not wait)."""
        self._k = max(self._k + 1, math.floor(self._cycles * CYCLE_S / self._period) + 1)
        until = round(self._k * self._period / CYCLE_S)
        if self._lockstep:
            while self._running and self._cycles < until:
                self._cycle()
            return
        self._in_step, self._pause_goal = True, None  # a pause's hold ends with it
        deadline = time.monotonic() + self._period + self.config.stale_after_s
        try:
            with self._cond:
                while self._running and self._cycles < until:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        self._latch("stale_state", left, 0.0, "the 1 kHz loop produced no state")
                        break
                    self._cond.wait(left)
        finally:
            self._last_tick, self._in_step = time.monotonic(), False

    # ---- the loop ---------------------------------------------------------------------------
    def _goal_of(self, cmd: CartesianCommand) -> tuple[CartesianCommand, Setpoint]:
        return cmd, Setpoint.of(cmd)

    def _run(self) -> None:
        while self._running:
            self._cycle()

    def _cycle(self) -> None:
        """One readOnce / law / writeOnce; an exception from the connection stops the arm."""
        ctl = self._ctl
        if ctl is None:
            raise RuntimeError("the backend is not started, or its control has ended")
        cfg = self.config
        try:
            s, dt = ctl.readOnce()
            t_read = time.perf_counter_ns()
            dt_s = float(dt.to_sec())
            cycles = round(dt_s / CYCLE_S)
            lost = cycles > 1  # cycles passed without a state of ours
            self._cycles += max(1, cycles)
            if dt_s > cfg.max_cycle_s and self.fault is None and self.stats.cycles > 0:
                self._latch(
                    "missed_cycle", dt_s, cfg.max_cycle_s, f"{dt_s * 1e3:.1f} ms between states"
                )
            q, dq = np.asarray(s.q, dtype=float), np.asarray(s.dq, dtype=float)
            terms = self._model.terms(q, dq, self._finger_width)
            snap = _Snapshot(self._cycles * CYCLE_S, q, dq, terms.tcp, terms.jacobian @ dq)
            if self._pause_goal is None and self._paused(cfg.pause_hold_s):
                # the tree paused: hold here until it commands
                self._pause_goal = self._goal_of(CartesianCommand(target=terms.tcp))
                if self._guiding:  # and the operator's guiding ends there, held
                    self._guiding, self._goal = False, self._pause_goal
            cmd, sp = self._pause_goal or self._goal
            error = pose_error(cmd.target, terms.tcp)
            if self._guiding:  # the operator moves the arm: no law, no tracking error
                tau, error = np.zeros(7), np.full(6, np.nan)
            else:
                tau = impedance_torques(
                    terms.jacobian, q, dq, error, sp, self._gains, terms.coriolis, TAU_MAX,
                    terms.jmj,
                )  # fmt: skip
            step = cfg.torque_rate * RATE_MARGIN * CYCLE_S
            tau = limit_rate(tau, np.asarray(s.tau_J_d, dtype=float), self._sent, step, lost)
            self._sent = tau
            torques = self._make_torques(tau.tolist())
            self.stats.record(t_read, time.perf_counter_ns(), *self._tracking(error, sp))
            ctl.writeOnce(torques)
        except Exception as exc:  # libfranka's reflexes and network errors: stop at once
            self._latch("arm_error", 0.0, 0.0, f"{type(exc).__name__}: {exc}")
            self._finish()
            return
        with self._cond:
            self._snap = snap
            self._cond.notify_all()
        if self._stop_at is not None and self._cycles >= self._stop_at:
            self._finish()

    def _tracking(self, error: NDArray, sp: Setpoint) -> tuple[float, int]:
        """The translation error the law acts on (force axes removed, m) and its kind."""
        free = (sp.rot6.T @ error) * (1.0 - sp.force_select)
        if sp.force_select.any():
            kind = FORCE
        elif self._moved_at is not None and self._cycles - self._moved_at <= self._period / CYCLE_S:
            kind = MOVING
        else:
            kind = STILL
        return float(np.linalg.norm(free[:3])), kind

    def _paused(self, after_s: float) -> bool:
        """No step() for `after_s` of wall time on a running robot (a lock-step plant's clock
        stops with the tree, so it never pauses under the loop)."""
        if self._lockstep or self.fault is not None:
            return False
        return not self._in_step and time.monotonic() - self._last_tick > after_s

    def _latch(self, limit: str, value: float, bound: float, detail: str) -> None:
        """The first stop wins: hold the pose the arm has now, arm.stop() after the hold."""
        if self.fault is not None:
            return
        snap = self._snap
        self.fault = SafetyStop(limit, value, bound, snap.time, detail)
        self._goal = self._goal_of(CartesianCommand(target=snap.tcp))
        self._guiding = False
        self._pause_goal = None
        self._stop_at = self._cycles + round(self.config.stop_hold_s / CYCLE_S)

    def _finish(self) -> None:
        """End the control: release the connection's control (a later start may take it) and
        stop the arm; after a reflex the arm has stopped itself and stop() may say so."""
        self._running = False
        self._ctl = None
        try:
            self.arm.stop()
        except Exception as exc:
            self.stop_error = f"{type(exc).__name__}: {exc}"
        finally:
            with self._cond:
                self._cond.notify_all()

    def _on_signal(self, signum: int, frame: object) -> None:
        name = signal.Signals(signum).name
        self._latch("signal", float(signum), 0.0, f"{name}: stopping the arm, the gripper holds")

    def loop_report(self) -> dict[str, Any]:
        """The loop's jitter and tracking error (for a run's report)."""
        return self.stats.summary()
