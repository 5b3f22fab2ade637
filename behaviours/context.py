"""The run context every leaf receives: robot, task spec and the tree clock.

One `RunContext` is shared by all leaves of a compiled tree. The runner sets `time` once per
tick, before ticking the root, so every leaf sees the same instant within a tick: tree time
(tick count / rate) without a robot, the robot's own clock (`RobotState.time`) with one.
Nothing here reads the wall clock; timeouts and waits stay reproducible in simulation.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # keep `crux validate` free of the simulator import
    from skills.robot import Robot


@dataclass
class RunContext:
    """What a leaf may touch besides its own config and the blackboard.

    `robot` is None for robot-free trees (validation, rendering, the basic leaves); a leaf
    that needs one raises at `setup()` time. `task` is the task spec mapping the tree was
    loaded with (empty when none was given). `rate` is the tick rate in Hz. `resources`
    holds what the leaves of one run share and build once (perception adapters, IK model).
    """

    robot: Robot | None = None
    task: Mapping[str, Any] = field(default_factory=dict)
    rate: float = 15.0
    time: float = 0.0
    resources: dict[str, Any] = field(default_factory=dict)

    def now(self) -> float:
        """Tree/robot time of the current tick in seconds."""
        return self.time
