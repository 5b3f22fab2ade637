"""Shared set-up for the skills tests: the real simulated cell and task specs from disk."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from project import ROOT

from crux.problems import Problems
from crux.sim_cell import build_cell
from crux.task import load_task, parse_task
from sim.sim_robot import SimRobot
from skills.reach import ReachabilityChecker
from skills.skill import Result, Skill
from skills.task_spec import TaskSpec


def task(name: str) -> tuple[dict[str, Any], TaskSpec]:
    problems = Problems()
    data, _ = load_task(str(ROOT / "tasks" / name / "task.yaml"), problems)
    assert data is not None, problems
    return data, parse_task(data)


_OPEN: list[SimRobot] = []


def robot(name: str, seed: int = 0) -> SimRobot:
    """A fresh cell; the previous one is closed first. A renderer left to the garbage
    collector was seen to blank another cell's wrist images (its GL context freed mid-run)."""
    while _OPEN:
        _OPEN.pop().close()
    data, _ = task(name)
    made = build_cell(data, seed).sim  # the bare cell: skills tests drive it directly
    _OPEN.append(made)
    return made


def checker(spec: TaskSpec) -> ReachabilityChecker:
    return ReachabilityChecker(spec.robot.description, spec.robot.tcp_site)


def run(
    skill: Skill, robot: SimRobot, max_ticks: int, each: Callable[[], None] | None = None
) -> tuple[Result, int]:
    """Tick `skill` (one control period per tick) until it finishes; (result, ticks)."""
    for tick in range(1, max_ticks + 1):
        result = skill.tick()
        if result.done:
            return result, tick
        robot.step()
        if each is not None:
            each()
    raise AssertionError(f"{type(skill).__name__} still running after {max_ticks} ticks")
