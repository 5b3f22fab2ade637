"""Autonomous data collection: run a collection tree once per episode, append to a dataset.

Each worker owns one simulated cell (fixture mode: the pick part at its fixture pose) under
the task's safety envelope, built where `crux run` and `crux eval` build theirs
(`crux.sim_cell.build_cell`), and the compiled tree; an episode is one run of the tree with a
fresh blackboard and the episode's seed (which seeds the scene reset, ds_grasp and
pi_explore). The `reset_scene` leaf calls the worker's reset: the cell back to the fixture
state with its envelope re-armed, and the fixture poses (known by construction of the
fixture, as the demonstration's poses are on hardware) written for the replay. Workers are
spawned processes; the parent is the only writer of the dataset, so an episode is committed
(fsync'd and renamed, `skills.learning.dataset`) the moment it arrives. A run that ends
without a recorded episode (the replay failed: a missed grasp; or it raised) is counted as
aborted and its seed skipped; so is a run the envelope stopped, whatever it recorded (the
exploration's safe sphere bounds where it goes, the envelope what it may command and meet).
More aborted runs than max(10, N) stop the job. Resume: committed seeds are never rerun; new
seeds continue after the largest committed one.

With a cell file (`CollectSpec.cell`), one cell in this process: a `fr3_standin` cell puts the
FR3 backend's loop between the envelope and the scene (`fr3.standin.StandinCell`: reset as the
simulated cell is); a `fr3` cell is a robot, without ground truth: the reset opens the fingers,
lifts the TCP and waits for the operator, the poses are the cell file's `fixture`, and a safety
stop ends the job (`CellStopped`). The episode's label is the same either way: the
exploration reached its goal, computed from the fixture poses (docs/hardware.md).
"""

from __future__ import annotations

import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from behaviours.context import RunContext
from crux.cell_file import STANDIN, CellUnfit, fixture_poses, load_cell
from crux.compiler import compile_tree
from crux.evaluation.trial import settle_heap
from crux.minari_meta import minari_fields
from crux.problems import Problems, TreeInvalid
from crux.runner import Runner
from crux.sim_cell import LOOKS_PARAM, build_cell, cell_params
from crux.task import load_task
from crux.workers import pool
from crux.yaml_source import deep_merge
from skills.learning.dataset import DatasetWriter, Episode, dataset_id
from skills.motion import CartesianMove
from skills.robot import CartesianCommand, Pose, Resettable, Robot
from skills.safety import envelope_of
from skills.skill import Status as SkillStatus

if TYPE_CHECKING:  # the FR3 backend (pinocchio) and the simulator: only when a cell needs them
    from fr3.robot import FR3Robot
    from fr3.standin import StandinCell
    from sim.sim_robot import SimRobot

OPEN_WIDTH = 0.08  # m: a robot's reset opens the fingers fully
FINGERS_S = 1.5  # s the reset waits for them (the Franka Hand: 0.05 m/s)
CLEARANCE = 0.08  # m the reset lifts the TCP before the operator reaches in


@dataclass(frozen=True)
class CollectSpec:
    """What a worker needs (plain data, picklable)."""

    tree: str
    task: str
    params: dict[str, Any] = field(default_factory=dict)
    max_ticks: int = 3000  # per episode run: replay + exploration stay far below
    cell: str | None = None  # a cell file: the episodes through its FR3 backend
    prompt: bool = True  # a robot's reset waits for the operator's Enter


@dataclass(frozen=True)
class EpisodeResult:
    seed: int
    episode: Episode | None
    reason: str  # why no episode was recorded ("" when one was)
    wall_s: float


class CellStopped(RuntimeError):
    """The envelope or the arm stopped a robot mid-episode: the collection ends there (the
    operator looks at the cell; `--resume` continues)."""


def wait_for_enter(message: str) -> bool:
    """Say `message` on stderr and wait for the operator: Enter, True; Ctrl-C, False. The FR3
    backend's SIGINT handler only stops the arm (which holds here anyway), so it is set aside
    meanwhile: under it Ctrl-C would be swallowed and the prompt would wait on."""
    print(message, file=sys.stderr, flush=True)
    if threading.current_thread() is not threading.main_thread():  # no handler of ours here
        sys.stdin.readline()
        return True
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        sys.stdin.readline()
        return True
    except KeyboardInterrupt:
        return False
    finally:
        signal.signal(signal.SIGINT, previous)


class EpisodeRunner:
    """One cell and the compiled collection tree, reused across episodes."""

    def __init__(self, spec: CollectSpec) -> None:
        problems = Problems()
        task, _ = load_task(spec.task, problems)
        if task is None:
            raise TreeInvalid(list(problems))
        cell = None
        if spec.cell is not None:
            cell = load_cell(spec.cell, problems)
            if cell is None:
                raise TreeInvalid(list(problems))
        task, params = cell_params(task, spec.params)  # a look: the simulated cell's
        self.objects = list(task["objects"])
        self.fixture: dict[str, Pose] | None = None  # a robot's: the cell file's
        self.loop: FR3Robot | StandinCell | None = None  # the FR3 backend, to stop at the end
        self.sim: SimRobot | None = None
        self._stopped = ""  # why a robot's reset could not go on
        if cell is not None and cell.backend != STANDIN:
            from crux.cell_robot import cell_robot

            if LOOKS_PARAM in spec.params:
                raise CellUnfit(f"{spec.cell}: {LOOKS_PARAM} draws looks in the simulated cell")
            self.fixture = fixture_poses(cell, spec.cell or "", self.objects)
            if cell.camera is None:  # checked before anything connects
                raise CellUnfit(f"{spec.cell}: an episode records the wrist camera's crop, and "
                                "the cell has no `camera` (docs/hardware.md)")  # fmt: skip
            made = cell_robot(task, None, cell)
            self.robot, self.loop = made.robot, made.backend
        else:
            if not (task.get("scene") or {}).get("name"):
                raise CellUnfit(f"task {spec.task} has no simulated scene to collect in")
            task = deep_merge(task, {"scene": {"fixture": True}})
            # the cell `crux run` and `crux eval` build: the scene under the task's envelope,
            # driven by the simulator's own law or, on a stand-in cell, the FR3 backend's loop
            drive = None
            if cell is not None:
                from fr3.cell import loop_config
                from fr3.standin import StandinCell

                config = loop_config(cell)

                def drive(sim: SimRobot) -> Robot:
                    self.loop = StandinCell(sim, config)
                    return self.loop

            built = build_cell(task, seed=0, drive=drive)
            self.sim, self.robot = built.sim, built.robot
        self.prompt = spec.prompt
        self.context = RunContext(robot=self.robot, task=task, reset_scene=self._reset)
        self.tree = compile_tree(
            spec.tree, task=task, task_file=spec.task, params=params, context=self.context
        )
        self.max_ticks = spec.max_ticks
        self._seed = 0

    def _reset(self) -> dict[str, Any]:
        if self.fixture is not None:
            self._operator_reset()
            return dict(self.fixture)
        assert isinstance(self.robot, Resettable) and self.sim is not None  # a SafeRobot
        self.robot.reset(self._seed)  # the cell and its envelope (`SafeRobot.reset`)
        truth = self.sim.ground_truth
        return {name: truth.object_pose(name) for name in self.objects}

    def _operator_reset(self) -> None:
        """A robot's reset: the fingers open (the part stays where the episode left it), the
        TCP goes CLEARANCE straight up at a walking pace, then the operator puts the parts at
        their fixture poses and presses Enter (at once without a prompt: a rig resets itself)."""
        robot = self.robot
        robot.gripper(OPEN_WIDTH, 0.0)
        hold = CartesianCommand.hold(robot.state())
        for _ in range(round(FINGERS_S / robot.period)):  # the hand's move runs on its own
            robot.command(hold)
            robot.step()
        here = robot.state().ee_pose
        move = CartesianMove(robot, None)
        move.start(Pose(here.p + np.array([0.0, 0.0, CLEARANCE]), here.q), speed=0.05)
        while not (done := move.tick()).done:
            robot.step()
        envelope = envelope_of(robot)
        if envelope is not None and envelope.stop is not None:
            self._stopped = envelope.stop.describe()
        elif done.status is not SkillStatus.SUCCESS:
            self._stopped = done.reason
        if self._stopped:  # the leaf fails with it, `run` ends the collection
            raise RuntimeError(f"the reset could not clear the part: {self._stopped}")
        if self.prompt and not wait_for_enter(
            f"episode seed {self._seed}: put {', '.join(self.objects)} at their fixture poses "
            "(the cell file's fixture), clear the workspace, then press Enter (Ctrl-C: stop)"
        ):
            self._stopped = "Ctrl-C at the operator's prompt"
            raise RuntimeError(self._stopped)

    def run(self, seed: int) -> EpisodeResult:
        settle_heap()  # the last episode's garbage collected, the survivors frozen
        started, cpu = time.perf_counter(), time.process_time()
        self._seed = seed
        context = self.context
        context.rng, context.episodes = np.random.default_rng(seed), []
        try:
            result = Runner(self.tree, max_ticks=self.max_ticks).run()
        except Exception as err:  # one broken episode must not end the collection
            last = traceback.format_exception_only(err)[-1].strip()
            return EpisodeResult(seed, None, f"error: {last}", time.perf_counter() - started)
        if self._stopped:
            raise CellStopped(f"episode seed {seed}: the reset could not clear the part: "
                              f"{self._stopped}")  # fmt: skip
        recorded = context.episodes
        wall = time.perf_counter() - started
        if result.safety is not None:  # what it recorded ran into a limit: not a datapoint
            assert result.failure is not None  # a safety stop always names itself
            reason = f"{result.failure.path}: {result.failure.reason}"
            if self.fixture is not None:  # a robot: nothing re-arms its envelope unseen
                raise CellStopped(f"episode seed {seed}: {reason}")
            return EpisodeResult(seed, None, reason, wall)
        if not recorded:
            why = result.failure.reason if result.failure else result.outcome.value
            where = f"{result.failure.path}: " if result.failure else ""
            return EpisodeResult(seed, None, f"{where}{why}", wall)
        episode = recorded[-1]
        cpu_s = round(time.process_time() - cpu, 4)  # this process, renderer threads included
        episode.attrs.update(seed=seed, wall_s=round(wall, 4), cpu_s=cpu_s)
        return EpisodeResult(seed, episode, "", wall)

    def close(self) -> None:
        """Stop the FR3 backend's loop (a robot's, a stand-in's), then free the scene."""
        if self.loop is not None:
            self.loop.close()
        if self.sim is not None:
            self.sim.close()


_WORKER: tuple[CollectSpec, EpisodeRunner] | None = None  # a worker process's own cell


def _run_in_worker(job: tuple[CollectSpec, int]) -> EpisodeResult:
    """One episode in a worker process (local or Ray), on the cell it built for `spec`."""
    global _WORKER
    spec, seed = job
    if _WORKER is None or _WORKER[0] != spec:
        if _WORKER is not None:
            _WORKER[1].close()
        _WORKER = (spec, EpisodeRunner(spec))
    return _WORKER[1].run(seed)


@dataclass
class Progress:
    """Live counters of one collection run (this session's and the dataset's)."""

    target: int
    episodes: int = 0  # committed, in the dataset
    successes: int = 0
    datapoints: int = 0
    aborted: int = 0
    session_episodes: int = 0
    started: float = field(default_factory=time.monotonic)
    last_reason: str = ""

    @property
    def elapsed(self) -> float:
        return time.monotonic() - self.started

    @property
    def success_rate(self) -> float:
        return self.successes / self.episodes if self.episodes else 0.0

    @property
    def eta(self) -> float | None:
        if not self.session_episodes:
            return None
        return self.elapsed / self.session_episodes * max(0, self.target - self.episodes)


def _results(
    spec: CollectSpec,
    seeds: Iterator[int],
    workers: int,
    ray_address: str | None,
    wanted: Callable[[], int],
) -> Iterator[EpisodeResult]:
    """Episode results as they finish, keeping `workers` runs (or, on Ray, one per cluster
    CPU) in flight while more are wanted."""
    if wanted() <= 0:
        return
    if workers == 1 and ray_address is None:
        runner = EpisodeRunner(spec)
        try:
            while wanted() > 0:
                yield runner.run(next(seeds))
        finally:
            runner.close()
        return
    with pool(workers, ray_address) as (jobs, capacity):
        flying: set[Future[EpisodeResult]] = set()
        while True:
            while len(flying) < min(capacity, wanted()):  # never more in flight than wanted
                flying.add(jobs.submit(_run_in_worker, (spec, next(seeds))))
            if not flying:
                return
            finished, flying = wait(flying, return_when=FIRST_COMPLETED)
            for future in finished:
                yield future.result()


def _create(spec: CollectSpec, out: Path, first: Episode, started: float) -> DatasetWriter:
    """The dataset at `out`, described for Minari's tools from its first episode's crop."""
    px = int(first.observations["wrist"].shape[1])
    crop = {"px": px, "radius": first.attrs["crop_radius"]}
    extra = {"tree": spec.tree, "task": spec.task, "params": spec.params, "cell": spec.cell,
             **minari_fields(spec.tree, spec.task, spec.params, crop)}  # fmt: skip
    return DatasetWriter.create(out, px, dataset_id(out), extra, started)


def collect(
    spec: CollectSpec,
    out: Path,
    episodes: int,
    *,
    workers: int = 1,
    ray_address: str | None = None,
    resume: bool = False,
    first_seed: int = 0,
    on_progress: Callable[[Progress], None] | None = None,
) -> Progress:
    """Collect until the dataset at `out` holds `episodes` episodes; see module docstring."""
    out = Path(out)
    exists = (out / "data" / "metadata.json").exists()
    if exists and not resume:
        raise FileExistsError(f"{out} already holds a dataset: pass --resume to continue it")
    started = time.monotonic()
    writer = DatasetWriter.open(out, started) if exists else None
    if writer is not None and writer.metadata.get("cell") != spec.cell:  # one cell per dataset
        where = writer.metadata.get("cell") or "the simulated cell"
        raise FileExistsError(f"{out} was collected on {where}: resume it there, or collect "
                              "into a new dataset (crux data merge joins them)")  # fmt: skip
    done = writer.episodes if writer is not None else []
    progress = Progress(
        target=episodes,
        episodes=len(done),
        successes=sum(bool(e.get("success")) for e in done),
        datapoints=sum(int(e["total_steps"]) for e in done),
        started=started,
    )
    start = max((int(e["seed"]) for e in done), default=first_seed - 1) + 1
    seeds = iter(range(start, start + 10**9))
    max_aborted = max(10, episodes)

    def wanted() -> int:
        return episodes - progress.episodes

    for result in _results(spec, seeds, workers, ray_address, wanted):
        if result.episode is None:
            progress.aborted += 1
            progress.last_reason = f"seed {result.seed}: {result.reason}"
            if progress.aborted > max_aborted:
                raise RuntimeError(f"{progress.aborted} runs recorded nothing; last: "
                                   f"{progress.last_reason}")  # fmt: skip
        elif progress.episodes < episodes:
            if writer is None:
                writer = _create(spec, out, result.episode, started)
            writer.append(result.episode)
            progress.episodes += 1
            progress.session_episodes += 1
            progress.successes += int(result.episode.success)
            progress.datapoints += result.episode.steps
        if on_progress is not None:
            on_progress(progress)
    return progress
