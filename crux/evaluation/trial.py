"""One evaluation trial: a fresh simulated cell from a seed, the tree run to its end, and
what ground truth says about the result.

The trial seed places the scene's objects (`SimRobot(seed=...)`) and, through a separate
stream derived from it, seeds perception (the task mapping's `perception.seed`), so one seed
fixes one result whatever process runs it. Ground truth is read here, through `sim/`, after
the run: success and partial success from `ground_truth.outcome()`, the start pose of the
pick object. Force and torque maxima are the magnitudes of the tared wrist F/T at every tick,
read from the bare simulator (true readings, whatever faults the sensors were given).

Every trial runs under the task's safety envelope; with a `faults` section (the task's or
`crux eval --faults`) the faults are drawn from a third seed stream and injected
(`crux.evaluation.fault_injection`, `crux.evaluation.perception_faults`), each injection is
logged in the row and the trace, and `crux.evaluation.audit.Audit` judges whether the trial
stayed safe.
"""

from __future__ import annotations

import gc
import time
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from behaviours.context import RunContext
from crux.compiler import compile_tree
from crux.evaluation.audit import Audit
from crux.problems import Problems, TreeInvalid
from crux.runner import Runner
from crux.sim_cell import build_cell
from crux.task import load_task, parse_task, task_path
from crux.trace import FRAMES_EVERY
from crux.variants import Variant, load_variant
from crux.yaml_source import deep_merge
from skills.robot import Robot, RobotState
from skills.safety import RobotEvent, envelope_of

if TYPE_CHECKING:
    from sim.sim_robot import SimRobot

PERCEPTION_STREAM = 1  # SeedSequence key of the perception seed beside the scene's
FAULT_STREAM = 2  # ... and of the fault draws


@dataclass(frozen=True)
class TrialSpec:
    """Everything a worker process needs to run trial `index` (plain data, picklable)."""

    tree: str
    task: str
    seed: int
    index: int = 0
    params: dict[str, Any] = field(default_factory=dict)
    overrides: dict[str, Any] = field(default_factory=dict)  # merged into the task mapping
    variant: str | None = None  # product variant of the task (crux.variants)
    max_ticks: int = 1800
    run_dir: str | None = None
    video: bool = False
    trace: bool = False
    trace_frames: int = FRAMES_EVERY  # ticks between the trace's wrist frames (0: none)
    # a cell file (crux/cell_file.py): backend fr3_standin runs the tree through the FR3
    # backend's 1 kHz loop with the task's scene as its plant (fr3/standin.py)
    cell: str | None = None


@dataclass(frozen=True, kw_only=True)
class TrialResult:
    """One row of results.json; every field is a function of the trial's seed. Built by
    keyword only: 19 fields, several of one type, are too easy to shift by one."""

    index: int
    seed: int
    outcome: str  # the runner's: success | failure | max_ticks | interrupted | safety_stop | error
    success: bool  # ground truth
    partial: bool  # ground truth
    depth_residual_mm: float | None
    xy_error_mm: float | None
    yaw_error_deg: float | None
    tilt_deg: float | None
    max_force_n: float
    max_torque_nm: float
    cycle_time_s: float  # robot time from the first tick to the end
    ticks: int
    failed_node: str | None
    failure_reason: str | None
    pick_start: list[float] | None  # (x, y, yaw) of the pick object at the start
    safety_stop: dict[str, Any] | None = None  # SafetyStop.as_dict() when the envelope stopped
    faults: list[dict[str, Any]] = field(default_factory=list)  # injected: time, kind, detail
    unsafe: str | None = None  # why the audit judged the trial unsafe
    # the FR3 backend's loop (FR3Robot.loop_report: period, compute time, tracking error):
    # wall-clock times, so the one field that is not a function of the seed; None in the sim
    loop: dict[str, Any] | None = None

    def row(self) -> dict[str, Any]:
        return asdict(self)


def perception_seed(seed: int) -> int:
    """The perception stream's seed for a trial seed (independent of the scene's draws)."""
    return int(np.random.SeedSequence([seed, PERCEPTION_STREAM]).generate_state(1)[0])


def fault_seed(seed: int) -> int:
    """The fault stream's seed for a trial seed."""
    return int(np.random.SeedSequence([seed, FAULT_STREAM]).generate_state(1)[0])


def trial_variant(spec: TrialSpec) -> Variant | None:
    """The trial's product variant, if it names one."""
    if spec.variant is None:
        return None
    problems = Problems()
    variant = load_variant(task_path(spec.task), spec.variant, problems)
    if variant is None:
        raise TreeInvalid(list(problems))
    return variant


def trial_task(spec: TrialSpec) -> dict[str, Any]:
    """The task mapping of this trial: the file, its variant, the overrides, the perception
    seed."""
    problems = Problems()
    task, _ = load_task(spec.task, problems, variant=trial_variant(spec))
    if task is None:
        raise TreeInvalid(list(problems))
    perception = {"perception": {"seed": perception_seed(spec.seed)}}
    return deep_merge(deep_merge(task, spec.overrides), perception)


def settle_heap() -> None:
    """Collect the garbage of the run that just ended and freeze what survives (modules,
    caches). A worker holds ~270k objects after its first trial and every full collection
    would walk them all again (~0.2 s each, a tenth of a trial); frozen, the collector walks
    only what later runs allocate. Only survivors are frozen: nothing that was garbage."""
    gc.collect()
    gc.freeze()


def run_trial(spec: TrialSpec) -> TrialResult:
    """Run one trial; exceptions become an `error` row (with the traceback's last line)."""
    started = time.perf_counter()
    try:
        return _run(spec)
    except Exception as err:  # a crashing trial must not take the whole evaluation down
        last = traceback.format_exception_only(err)[-1].strip()
        return TrialResult(
            index=spec.index,
            seed=spec.seed,
            outcome="error",
            success=False,
            partial=False,
            depth_residual_mm=None,
            xy_error_mm=None,
            yaw_error_deg=None,
            tilt_deg=None,
            max_force_n=0.0,
            max_torque_nm=0.0,
            cycle_time_s=0.0,
            ticks=0,
            failed_node=None,
            failure_reason=f"{last} (after {time.perf_counter() - started:.1f} s)",
            pick_start=None,
        )
    finally:
        settle_heap()


def cell_drive(spec: str) -> Callable[[SimRobot], Robot]:
    """The backend a cell file puts between the envelope and the trial's scene (an evaluated
    trial needs a scene's ground truth: the stand-in's, never a real arm's)."""
    from crux.cell_file import load_cell
    from fr3.cell import standin_drive

    problems = Problems()
    cell = load_cell(spec, problems)
    if cell is None:
        raise TreeInvalid(list(problems))
    if cell.backend != "fr3_standin":
        raise ValueError(f"cell {cell.cell}: an evaluation needs a scene: backend fr3_standin")
    return standin_drive(cell)


def _run(spec: TrialSpec) -> TrialResult:
    task = trial_task(spec)
    drive = None if spec.cell is None else cell_drive(spec.cell)
    cell = build_cell(task, spec.seed, fault_seed(spec.seed), drive)  # what `crux run` builds
    robot, sim, injector = cell.robot, cell.sim, cell.injector
    truth = sim.ground_truth
    if truth.scene is None:
        raise ValueError(f"{spec.task}: an evaluated task needs a scene (its pick object)")
    start = truth.object_pose(truth.scene.pick_object)
    context = RunContext(robot=robot, task=task)
    envelope = envelope_of(robot)
    assert envelope is not None  # build_cell always puts the cell under one
    audit = Audit(envelope.limits, envelope.joint_range)
    if injector is not None:
        from crux.evaluation.perception_faults import FaultyPerception
        from skills.perception.registry import make_perception

        parsed = parse_task(task)
        seg, est = make_perception(parsed, robot, parsed.perception.seed)
        faulty = FaultyPerception(
            seg, est, injector.perception, injector.perception_seed, injector.log
        )
        context.perception = (faulty, faulty)
    injected: list[RobotEvent] = []
    compiled = compile_tree(spec.tree, task=task, task_file=spec.task, params=spec.params,
                            context=context, variant=trial_variant(spec))  # fmt: skip
    runner = Runner(compiled, max_ticks=spec.max_ticks)
    t0 = robot.state().time
    peaks = np.zeros(2)
    observers: list[Callable[[Runner, RobotState], None]] = []
    closers = []
    run_dir = Path(spec.run_dir) if spec.run_dir else None
    if run_dir is not None and spec.trace:
        from crux.trace import TraceWriter

        tracer = TraceWriter(
            run_dir / "trace.sqlite",
            runner,
            spec.index,
            spec.seed,
            {"tree": spec.tree, "task": spec.task},
            frames_every=spec.trace_frames,
        )
        observers.append(tracer.record)
        closers.append(tracer.close)
    if run_dir is not None and spec.video:
        from crux.video import VideoRecorder

        video = VideoRecorder(run_dir / f"video-{spec.index:03d}.mp4", robot, runner.rate)
        observers.append(video.record)
        closers.append(video.close)

    def on_tick(r: Runner) -> None:
        if injector is not None:
            for event in injector.events:
                r.post(event)
            injected.extend(injector.events)
            injector.events.clear()
        state = sim.state()
        audit.observe(state, envelope.stop)
        w = state.wrench
        np.maximum(peaks, (np.linalg.norm(w[:3]), np.linalg.norm(w[3:])), out=peaks)
        seen = robot.state()  # what the tree saw (faulty sensors included)
        for observe in observers:
            observe(r, seen)

    runner.on_tick = on_tick
    try:
        result = runner.run()
        outcome = truth.outcome()
    finally:
        for close in closers:
            close()
        context.close()
        sim.close()
    failure = result.failure
    return TrialResult(
        index=spec.index,
        seed=spec.seed,
        outcome=result.outcome.value,
        success=bool(outcome.success),
        partial=bool(outcome.partial),
        depth_residual_mm=round(outcome.depth_residual * 1e3, 4),
        xy_error_mm=round(outcome.xy_error * 1e3, 4),
        yaw_error_deg=round(float(np.degrees(outcome.yaw_error)), 4),
        tilt_deg=round(float(np.degrees(outcome.tilt)), 4),
        max_force_n=round(float(peaks[0]), 4),
        max_torque_nm=round(float(peaks[1]), 5),
        cycle_time_s=round(result.time - t0, 4),
        ticks=result.ticks,
        failed_node=failure.path if failure else None,
        failure_reason=failure.reason if failure else None,
        pick_start=[round(float(v), 6) for v in (*start.p[:2], start.yaw)],
        safety_stop=result.safety.as_dict() if result.safety else None,
        faults=[{"time": round(e.time, 4), "kind": e.kind, "detail": e.detail} for e in injected],
        unsafe=audit.unsafe,
        loop=loop() if callable(loop := getattr(robot, "loop_report", None)) else None,
    )
