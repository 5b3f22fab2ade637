"""Tree semantics on the real py_trees runtime: retry, timeout, fallback, guard, parallel,
subtrees, time, failure causes. Trees are written as YAML, compiled and ticked by the Runner."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from behaviours.context import RunContext
from behaviours.leaf import Leaf
from behaviours.registry import load_registry
from crux.compiler import CompiledTree, compile_tree
from crux.runner import Runner, RunStatus
from skills.robot import CartesianCommand, Pose, RGBDFrame, RobotState


def tree(tmp_path: Path, text: str, name: str = "t.yaml", **kwargs: Any) -> CompiledTree:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return compile_tree(path, **kwargs)


def board(key: str) -> Any:
    return py_trees.blackboard.Blackboard.get(key)


def test_retry_runs_the_child_attempts_times_then_fails(tmp_path: Path) -> None:
    t = tree(
        tmp_path,
        """
        root:
          retry:
            attempts: 3
            child: {running: {name: flaky, ticks: 1, then: failure}}
        """,
    )
    result = Runner(t, rate=10).run()
    flaky = t.find("retry/flaky")
    assert result.outcome == RunStatus.FAILURE
    assert flaky.starts == 3
    assert flaky.halts == 0  # finishing (even with FAILURE) is not a preemption
    assert result.ticks == 6  # each attempt: one RUNNING tick, one FAILURE tick
    assert result.failure is not None and result.failure.path == "retry/flaky"


def test_retry_stops_at_the_first_success(tmp_path: Path) -> None:
    t = tree(tmp_path, "root: {retry: {attempts: 4, child: {running: {ticks: 2}}}}")
    result = Runner(t, rate=10).run()
    assert result.outcome == RunStatus.SUCCESS
    assert t.find("retry/running").starts == 1


def test_timeout_fires_in_tree_time_while_the_child_stays_running(tmp_path: Path) -> None:
    t = tree(
        tmp_path,
        """
        root:
          timeout:
            seconds: 0.5
            child: {running: {name: stuck, ticks: 1000}}
        """,
    )
    result = Runner(t, rate=10).run()  # no wall-clock pacing: only tree time passes
    stuck = t.find("timeout/stuck")
    assert result.outcome == RunStatus.FAILURE
    # ticked at t = 0.0 .. 0.4 (5 ticks); at t = 0.5 the deadline passes before the child runs
    assert result.ticks == 6
    assert stuck._count == 5
    assert stuck.halts == 1
    assert result.failure is not None
    assert result.failure.path == "timeout"
    assert result.failure.reason == "timed out after 0.5 s"
    assert result.failure.time == pytest.approx(0.5)


def test_timeout_scales_with_the_rate_and_lets_a_quick_child_finish(tmp_path: Path) -> None:
    t = tree(tmp_path, "root: {timeout: {seconds: 0.5, child: {running: {ticks: 1000}}}}")
    assert Runner(t, rate=100).run().ticks == 51
    quick = tree(tmp_path, "root: {timeout: {seconds: 0.5, child: {running: {ticks: 3}}}}")
    result = Runner(quick, rate=10).run()
    assert result.outcome == RunStatus.SUCCESS
    assert quick.find("timeout/running").halts == 0


def test_reactive_fallback_halts_the_running_child_when_a_higher_priority_succeeds(
    tmp_path: Path,
) -> None:
    t = tree(
        tmp_path,
        """
        root:
          reactive_fallback:
            - check: {name: done, key: done, equals: true}
            - running: {name: work, ticks: 100}
        """,
    )
    runner = Runner(t, rate=10)
    for _ in range(3):
        assert runner.tick() == Status.RUNNING
    work = t.find("reactive_fallback/work")
    assert work.halts == 0
    py_trees.blackboard.Blackboard.set("/done", True)
    assert runner.tick() == Status.SUCCESS
    assert work.halts == 1
    assert work._count == 3


def test_memory_fallback_moves_on_after_a_failure(tmp_path: Path) -> None:
    t = tree(
        tmp_path,
        """
        root:
          fallback:
            - running: {name: first, ticks: 2, then: failure}
            - running: {name: second, ticks: 1}
        """,
    )
    result = Runner(t, rate=10).run()
    assert result.outcome == RunStatus.SUCCESS
    assert result.ticks == 4  # first: R, R, F (and second starts: R); then second: S
    assert t.find("fallback/first").halts == 0


def test_guard_preempts_the_running_child_and_halts_it_exactly_once(tmp_path: Path) -> None:
    t = tree(
        tmp_path,
        """
        root:
          sequence:
            - set: {key: holding, value: true}
            - guard:
                name: carry
                condition: {check: {name: holding, key: holding, equals: true}}
                child: {running: {name: move, ticks: 100}}
        """,
    )
    runner = Runner(t, rate=10)
    for _ in range(4):
        assert runner.tick() == Status.RUNNING
    move = t.find("sequence/carry/move")
    py_trees.blackboard.Blackboard.set("/holding", False)
    assert runner.tick() == Status.FAILURE  # the very tick the condition turns false
    assert move.halts == 1
    assert move._count == 4
    runner.halt()  # stopping the finished tree again must not halt the leaf twice
    t.root.stop(Status.INVALID)
    assert move.halts == 1
    assert runner.failure is not None
    assert runner.failure.path == "sequence/carry/holding"
    assert runner.failure.reason == "'holding' is False, expected equals True"


def test_reactive_sequence_rechecks_conditions_but_a_memory_sequence_does_not(
    tmp_path: Path,
) -> None:
    text = """
        root:
          {kind}:
            - check: {{key: ok, equals: true}}
            - running: {{name: work, ticks: 10}}
        """
    for kind, expected in (("reactive_sequence", Status.FAILURE), ("sequence", Status.RUNNING)):
        t = tree(tmp_path, text.format(kind=kind))
        runner = Runner(t, rate=10)
        py_trees.blackboard.Blackboard.set("/ok", True)
        runner.tick()
        py_trees.blackboard.Blackboard.set("/ok", False)
        assert runner.tick() == expected, kind
        assert t.find(f"{kind}/work").halts == (1 if expected == Status.FAILURE else 0)


def test_parallel_thresholds_tolerate_a_failure_and_halt_the_rest(tmp_path: Path) -> None:
    t = tree(
        tmp_path,
        """
        root:
          parallel:
            success: one
            failure: all
            children:
              - fail: {reason: camera A occluded}
              - running: {name: camera_b, ticks: 2}
              - running: {name: slow, ticks: 50}
        """,
    )
    result = Runner(t, rate=10).run()
    assert result.outcome == RunStatus.SUCCESS
    assert result.ticks == 3
    assert t.find("parallel/slow").halts == 1
    assert t.find("parallel/camera_b").halts == 0


def test_parallel_fails_once_success_is_unreachable(tmp_path: Path) -> None:
    t = tree(
        tmp_path,
        """
        root:
          parallel:
            success: all
            failure: all
            children:
              - fail
              - running: {ticks: 50}
        """,
    )
    result = Runner(t, rate=10).run()
    assert result.outcome == RunStatus.FAILURE
    assert result.ticks == 1
    assert t.find("parallel/running").starts == 0  # decided at the first child, as BT.CPP


def test_repeat_and_inverter(tmp_path: Path) -> None:
    t = tree(tmp_path, "root: {repeat: {times: 3, child: {running: {ticks: 0}}}}")
    assert Runner(t, rate=10).run().outcome == RunStatus.SUCCESS
    assert t.find("repeat/running").starts == 3
    inv = tree(tmp_path, "root: {inverter: {child: succeed}}")
    result = Runner(inv, rate=10).run()
    assert result.outcome == RunStatus.FAILURE
    assert result.failure is not None and result.failure.path == "inverter"
    assert Runner(tree(tmp_path, "root: {inverter: {child: fail}}")).run().outcome == "success"


def test_wait_counts_tree_time(tmp_path: Path) -> None:
    t = tree(tmp_path, "root: {wait: {seconds: 0.3}}")
    result = Runner(t, rate=10).run()
    assert result.outcome == RunStatus.SUCCESS
    assert result.ticks == 4  # t = 0.0, 0.1, 0.2 RUNNING; 0.3 SUCCESS


def test_subtree_params_defaults_and_overrides(tmp_path: Path) -> None:
    (tmp_path / "sub.yaml").write_text(
        textwrap.dedent(
            """
            tree: place
            params:
              target: {}
              force: {default: "${task.limits.force}"}
              tries: {default: 2}
            root:
              sequence:
                - set: {key: "${params.target}_force", value: "${params.force}"}
                - set: {key: "${params.target}_tries", value: "${params.tries}"}
                - log: {message: "placing ${params.target} with ${params.force} N"}
            """
        )
    )
    t = tree(
        tmp_path,
        """
        root:
          sequence:
            - subtree: {name: brick, file: sub.yaml, params: {target: brick}}
            - subtree: {name: peg, file: sub.yaml, params: {target: peg, force: 4.5, tries: 5}}
        """,
        task={"limits": {"force": 12.0}},
    )
    assert Runner(t, rate=10).run().outcome == RunStatus.SUCCESS
    assert board("/brick_force") == 12.0  # default, itself a task reference
    assert board("/brick_tries") == 2
    assert board("/peg_force") == 4.5
    assert board("/peg_tries") == 5
    log = t.find("sequence/peg/sequence/log")
    assert log.config.message == "placing peg with 4.5 N"
    assert log.context.task == {"limits": {"force": 12.0}}  # leaves see the same spec


def test_failure_reason_names_the_failing_leaf_and_max_ticks_halts(tmp_path: Path) -> None:
    t = tree(
        tmp_path,
        """
        root:
          sequence:
            name: main
            children:
              - succeed
              - fail: {name: grasp, reason: fingers closed on nothing}
        """,
    )
    result = Runner(t).run()
    assert result.exit_code == 1
    assert result.failure is not None
    assert (result.failure.path, result.failure.reason) == (
        "main/grasp",
        "fingers closed on nothing",
    )
    slow = tree(tmp_path, "root: {sequence: [{running: {name: slow, ticks: 99}}]}")
    result = Runner(slow, max_ticks=5).run()
    assert result.outcome == RunStatus.MAX_TICKS and result.exit_code == 1
    assert result.halted == ["sequence/slow"]
    assert slow.find("sequence/slow").halts == 1


def test_interrupt_halts_every_running_leaf(tmp_path: Path) -> None:
    t = tree(
        tmp_path,
        """
        root:
          parallel:
            - running: {name: arm, ticks: 99}
            - running: {name: gripper, ticks: 99}
        """,
    )
    runner = Runner(t, rate=10)

    def stop_after_three(r: Runner) -> None:
        if r.ticks == 3:
            r.interrupt()

    runner.on_tick = stop_after_three
    result = runner.run()
    assert result.outcome == RunStatus.INTERRUPTED and result.exit_code == 130
    assert sorted(result.halted) == ["parallel/arm", "parallel/gripper"]
    assert [t.find(p).halts for p in result.halted] == [1, 1]


def test_statistics_count_ticks_and_outcomes_per_node(tmp_path: Path) -> None:
    t = tree(tmp_path, "root: {sequence: [{running: {ticks: 2}}, succeed]}")
    result = Runner(t, rate=10).run()
    stats = {s.path: s for s in result.stats}
    assert list(stats) == ["sequence", "sequence/running", "sequence/succeed"]
    assert stats["sequence"].ticks == 3 and stats["sequence"].successes == 1
    assert stats["sequence/running"].ticks == 3 and stats["sequence/running"].successes == 1
    assert stats["sequence/succeed"].ticks == 1
    assert all(s.self_time > 0 and s.max_time <= s.self_time for s in result.stats)


class ClockRobot:
    """A minimal Robot that only keeps time: enough to check the runner's time contract."""

    period = 0.05
    cameras: tuple[str, ...] = ()

    def __init__(self) -> None:
        self.t = 100.0
        self.steps = 0

    def state(self) -> RobotState:
        z = np.zeros(7)
        return RobotState(self.t, z, z, Pose(), np.zeros(6), np.zeros(6), 0.08, False, np.zeros(2))

    def command(self, cmd: CartesianCommand) -> None:
        raise AssertionError("no leaf here commands the robot")

    def gripper(self, width: float, force: float) -> None:
        raise AssertionError("no leaf here moves the gripper")

    def capture(self, camera: str) -> RGBDFrame:
        raise AssertionError("no leaf here captures")

    def step(self) -> None:
        self.steps += 1
        self.t += self.period


def test_with_a_robot_time_is_robot_time_and_each_tick_steps_it(tmp_path: Path) -> None:
    robot = ClockRobot()
    t = tree(
        tmp_path,
        "root: {timeout: {seconds: 0.5, child: {running: {ticks: 99}}}}",
        context=RunContext(robot=robot),
    )
    with pytest.raises(ValueError, match="does not match the robot's 20 Hz"):
        Runner(t, rate=10)
    runner = Runner(t)  # the robot's rate: 1 / period
    assert runner.context.rate == pytest.approx(20.0)
    result = runner.run()
    assert result.outcome == RunStatus.FAILURE
    assert result.ticks == 11  # 0.5 s of robot time at 0.05 s per step
    assert robot.steps == result.ticks
    assert result.time == pytest.approx(100.55)


class Explode(Leaf):
    """Raises on its third tick: a skill bug."""

    def initialise(self) -> None:
        self.n = 0

    def update(self) -> Status:
        self.n += 1
        if self.n == 3:
            raise RuntimeError("skill bug")
        return Status.RUNNING


def test_an_exception_in_a_leaf_fails_it_and_halts_the_running_leaves(tmp_path: Path) -> None:
    """A raising leaf is a FAILURE with the exception as its reason, not a dead run: the
    parallel fails and halts its RUNNING child once, and the run reports the leaf."""
    registry = load_registry(plugins=False)
    registry.add("explode", Explode)  # this registry only: the global one is untouched
    t = tree(
        tmp_path,
        "root: {parallel: [{running: {name: arm, ticks: 99}}, explode]}",
        registry=registry,
    )
    result = Runner(t, rate=10).run()
    assert result.outcome == RunStatus.FAILURE and result.ticks == 3
    assert result.failure is not None and result.failure.path == "parallel/explode"
    assert result.failure.reason == "raised RuntimeError: skill bug"
    assert t.find("parallel/arm").halts == 1
