"""The run context every leaf receives: robot, task spec and the tree clock.

One `RunContext` is shared by all leaves of a compiled tree. The runner sets `time` once per
tick, before ticking the root, so every leaf sees the same instant within a tick: tree time
(tick count / rate) without a robot, the robot's own clock (`RobotState.time`) with one.
Nothing here reads the wall clock; timeouts and waits stay reproducible in simulation.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # keep `crux validate` free of the simulator, mink and torch imports
    import numpy as np
    import trimesh

    from skills.learning.dataset import Episode
    from skills.learning.policy import Policy
    from skills.perception.types import PoseEstimator, Segmenter
    from skills.reach import ReachabilityChecker
    from skills.robot import Pose, Robot
    from skills.task_spec import TaskSpec


@dataclass
class RunContext:
    """What a leaf may touch besides its own config and the blackboard.

    `robot` is None for robot-free trees (validation, rendering, the basic leaves); a leaf
    that needs one raises at `setup()` time. `task` is the task spec mapping the tree was
    loaded with (empty when none was given). `rate` is the tick rate in Hz.

    The rest is what the leaves of one run share, each built once on first use (None or
    empty until then) unless the driver sets it first: `spec` (the typed task spec), `ik`
    (the reachability checker), `perception` (the task's adapter pair; an evaluation with
    faults sets its faulty wrapper), `meshes` and `policies` by file path; and what
    `crux collect` sets per episode: `rng` (the episode's generator), `reset_scene` (back
    to the fixture state, returning the objects' poses) and `episodes` (what `record`
    appends finished episodes to).
    """

    robot: Robot | None = None
    task: Mapping[str, Any] = field(default_factory=dict)
    rate: float = 15.0
    time: float = 0.0
    spec: TaskSpec | None = None
    ik: ReachabilityChecker | None = None
    perception: tuple[Segmenter, PoseEstimator] | None = None
    meshes: dict[str, trimesh.Trimesh] = field(default_factory=dict)
    policies: dict[str, Policy] = field(default_factory=dict)
    rng: np.random.Generator | None = None
    reset_scene: Callable[[], dict[str, Pose]] | None = None
    episodes: list[Episode] = field(default_factory=list)

    def now(self) -> float:
        """Tree/robot time of the current tick in seconds."""
        return self.time

    def close(self) -> None:
        """Close what this run built that holds system resources (the oracle's renderers),
        each object once: left to the garbage collector, a GL context can be freed while
        another one renders, at a moment that depends on what the worker ran before."""
        built = (*(self.perception or ()), self.ik, *self.policies.values())
        for obj in {id(b): b for b in built}.values():
            close = getattr(obj, "close", None)
            if callable(close):
                close()
