"""BehaviorTree.CPP 4 conformance: scenarios from its own unit tests (tests/gtest_*.cpp),
translated to Crux trees and run tick by tick through the compiler and the Runner.

BT.CPP's asynchronous test actions (AsyncActionTest, TestNode with `async_delay`) become
`running` leaves, RUNNING for a number of ticks; its condition nodes and scripts become
`scripted` leaves that return a listed status per tick. Each test names its source test.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Literal

import pytest
from py_trees.common import Status
from pydantic import Field

from behaviours.basic import Running
from behaviours.context import RunContext
from behaviours.leaf import Leaf, LeafConfig
from behaviours.registry import Registry, load_registry
from crux.compiler import CompiledTree, compile_tree
from crux.runner import Runner

Result = Literal["success", "failure", "running"]
STATUS = {"success": Status.SUCCESS, "failure": Status.FAILURE, "running": Status.RUNNING}


class ScriptedConfig(LeafConfig):
    results: list[Result] = Field(default=["success"], min_length=1)


class Scripted(Leaf[ScriptedConfig]):
    """Returns `results[i]` on its i-th tick, the last one from then on; counts its ticks.

    A test may replace `results` between ticks (BT.CPP's `setExpectedResult`)."""

    Config = ScriptedConfig

    def __init__(self, name: str, config: ScriptedConfig, context: RunContext) -> None:
        super().__init__(name, config, context)
        self.results: list[Result] = list(config.results)
        self.ticks = 0
        self.halts = 0

    def update(self) -> Status:
        result = self.results[min(self.ticks, len(self.results) - 1)]
        self.ticks += 1
        return STATUS[result]

    def halt(self) -> None:
        self.halts += 1


@pytest.fixture(scope="module")
def registry() -> Registry:
    registry = load_registry(plugins=False)
    registry.add("scripted", Scripted)
    return registry


def build(tmp_path: Path, registry: Registry, text: str) -> tuple[CompiledTree, Runner]:
    path = tmp_path / "t.yaml"
    path.write_text(textwrap.dedent(text))
    tree = compile_tree(path, registry=registry)
    return tree, Runner(tree, rate=10)


def ticks_until_done(runner: Runner, limit: int = 50) -> tuple[Status, int]:
    """BT.CPP's `tickWhileRunning`: the final status and the ticks it took."""
    for n in range(1, limit + 1):
        status = runner.tick()
        if status != Status.RUNNING:
            return status, n
    raise AssertionError(f"still RUNNING after {limit} ticks")


def scripted(tree: CompiledTree, path: str) -> Scripted:
    node = tree.find(path)
    assert isinstance(node, Scripted)
    return node


def running(tree: CompiledTree, path: str) -> Running:
    node = tree.find(path)
    assert isinstance(node, Running)
    return node


SIMPLE_PARALLEL = """
    root:
      parallel:
        name: p
        success: {success}
        failure: {failure}
        children:
          - scripted: {{name: condition_1, results: [{c}]}}
          - running: {{name: action_1, ticks: {a1}, then: {r}}}
          - scripted: {{name: condition_2, results: [{c}]}}
          - running: {{name: action_2, ticks: {a2}, then: {r}}}
    """


def simple_parallel(
    tmp_path: Path,
    registry: Registry,
    success: str = "all",
    failure: str = "one",
    c: str = "success",
    r: str = "success",
    a1: int = 1,
    a2: int = 2,
) -> tuple[CompiledTree, Runner]:
    text = SIMPLE_PARALLEL.format(success=success, failure=failure, c=c, r=r, a1=a1, a2=a2)
    return build(tmp_path, registry, text)


def test_parallel_conditions_true(tmp_path: Path, registry: Registry) -> None:
    """gtest_parallel.cpp: SimpleParallelTest.ConditionsTrue (success all, failure 1)."""
    t, runner = simple_parallel(tmp_path, registry)
    assert runner.tick() == Status.RUNNING
    assert runner.tick() == Status.RUNNING
    assert t.find("p/action_1").status == Status.SUCCESS
    assert t.find("p/action_2").status == Status.RUNNING
    assert runner.tick() == Status.SUCCESS
    assert scripted(t, "p/condition_1").ticks == 1  # a finished child is not ticked again
    assert running(t, "p/action_2").halts == 0


def test_parallel_threshold_3(tmp_path: Path, registry: Registry) -> None:
    """gtest_parallel.cpp: SimpleParallelTest.Threshold_3 (action_2 still RUNNING, halted)."""
    t, runner = simple_parallel(tmp_path, registry, success="3", a2=5)
    assert runner.tick() == Status.RUNNING
    assert runner.tick() == Status.SUCCESS
    assert running(t, "p/action_2").halts == 1


def test_parallel_threshold_2_returns_before_the_last_child(
    tmp_path: Path, registry: Registry
) -> None:
    """gtest_parallel.cpp: SimpleParallelTest.Threshold_2: the second success is the third
    child, so the parallel returns there and action_2 is never ticked (stays IDLE)."""
    t, runner = simple_parallel(tmp_path, registry, success="2")
    assert runner.tick() == Status.SUCCESS
    assert running(t, "p/action_1").halts == 1
    assert running(t, "p/action_2").starts == 0


def test_parallel_threshold_failure_all(tmp_path: Path, registry: Registry) -> None:
    """gtest_parallel.cpp: SimpleParallelTest.Threshold_thresholdFneg1 (failure -1 = all)."""
    t, runner = simple_parallel(
        tmp_path, registry, success="1", failure="all", c="failure", r="failure", a2=1
    )
    assert runner.tick() == Status.RUNNING
    assert runner.tick() == Status.FAILURE


def test_parallel_checks_the_thresholds_after_each_child(
    tmp_path: Path, registry: Registry
) -> None:
    """parallel_node.cpp: ParallelNode::tick checks success, then failure, after every
    child: with success 1, failure 1 and [fail, succeed] it fails at the first child and
    never ticks the second. `decide: after_all` is Crux's earlier order (success wins)."""
    text = """
        root:
          parallel:
            success: one
            failure: one
            {decide}
            children:
              - scripted: {{name: bad, results: [failure]}}
              - scripted: {{name: good, results: [success]}}
        """
    t, runner = build(tmp_path, registry, text.format(decide=""))
    assert runner.tick() == Status.FAILURE
    assert scripted(t, "parallel/good").ticks == 0
    t, runner = build(tmp_path, registry, text.format(decide="decide: after_all"))
    assert runner.tick() == Status.SUCCESS
    assert scripted(t, "parallel/good").ticks == 1


COMPLEX_PARALLEL = """
    root:
      parallel:
        name: root
        success: 2
        children:
          - parallel:
              name: par1
              success: {left_success}
              failure: {left_failure}
              children:
                - scripted: {{name: condition_1, results: [{cl}]}}
                - running: {{name: action_1, ticks: 1}}
                - scripted: {{name: condition_2, results: [{cl}]}}
                - running: {{name: action_2, ticks: 2}}
          - parallel:
              name: par2
              success: 1
              failure: {right_failure}
              children:
                - scripted: {{name: condition_3, results: [{cr}]}}
                - running: {{name: action_3, ticks: 1}}
    """


def complex_parallel(
    tmp_path: Path,
    registry: Registry,
    cl: str = "success",
    cr: str = "success",
    left_success: int = 3,
    left_failure: int = 1,
    right_failure: int = 1,
) -> tuple[CompiledTree, Runner]:
    text = COMPLEX_PARALLEL.format(
        left_success=left_success,
        left_failure=left_failure,
        right_failure=right_failure,
        cl=cl,
        cr=cr,
    )
    return build(tmp_path, registry, text)


def test_complex_parallel_left_false(tmp_path: Path, registry: Registry) -> None:
    """gtest_parallel.cpp: ComplexParallelTest.ConditionsLeftFalse: par1 fails as soon as
    success is unreachable (two conditions failed, success 3 of 4), and the root fails at
    once: par2 is never ticked."""
    t, runner = complex_parallel(tmp_path, registry, cl="failure", left_failure=3)
    assert runner.tick() == Status.FAILURE
    assert running(t, "root/par1/action_1").halts == 1
    assert running(t, "root/par1/action_2").starts == 0
    assert scripted(t, "root/par2/condition_3").ticks == 0


def test_complex_parallel_right_false(tmp_path: Path, registry: Registry) -> None:
    """gtest_parallel.cpp: ComplexParallelTest.ConditionRightFalse: par2's condition fails
    (failure 1), so the root fails in the first tick and halts par1's actions."""
    t, runner = complex_parallel(tmp_path, registry, cr="failure")
    assert runner.tick() == Status.FAILURE
    assert running(t, "root/par1/action_1").halts == 1
    assert running(t, "root/par1/action_2").halts == 1
    assert running(t, "root/par2/action_3").starts == 0


def test_complex_parallel_right_false_failure_2(tmp_path: Path, registry: Registry) -> None:
    """gtest_parallel.cpp: ComplexParallelTest.ConditionRightFalse_thresholdF_2."""
    t, runner = complex_parallel(tmp_path, registry, cr="failure", right_failure=2)
    assert runner.tick() == Status.RUNNING
    assert t.find("root/par2").status == Status.RUNNING
    assert t.find("root/par2/action_3").status == Status.RUNNING
    assert runner.tick() == Status.SUCCESS


def test_failing_parallel(tmp_path: Path, registry: Registry) -> None:
    """gtest_parallel.cpp: Parallel.FailingParallel (success 1, failure 3): SUCCESS once
    `first` succeeds; `second` failed once, `third` never finished."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          parallel:
            success: 1
            failure: 3
            children:
              - running: {name: first, ticks: 2}
              - running: {name: second, ticks: 1, then: failure}
              - running: {name: third, ticks: 3}
        """,
    )
    assert ticks_until_done(runner) == (Status.SUCCESS, 3)
    assert running(t, "parallel/second").starts == 1
    assert running(t, "parallel/third").halts == 1


@pytest.mark.parametrize(("failure", "expected"), [(1, Status.FAILURE), (2, Status.SUCCESS)])
def test_parallel_all(tmp_path: Path, registry: Registry, failure: int, expected: Status) -> None:
    """gtest_parallel.cpp: Parallel.ParallelAll (max_failures 1 fails, 2 succeeds): every
    child runs to its end once, whatever failed before."""
    t, runner = build(
        tmp_path,
        registry,
        f"""
        root:
          parallel_all:
            failure: {failure}
            children:
              - running: {{name: first, ticks: 1, then: failure}}
              - running: {{name: second, ticks: 3}}
              - running: {{name: third, ticks: 3}}
        """,
    )
    assert ticks_until_done(runner) == (expected, 4)
    for name in ("first", "second", "third"):
        leaf = running(t, f"parallel_all/{name}")
        assert (leaf.starts, leaf.halts) == (1, 0), name


ISSUE_636 = """
    root:
      {kind}:
        - set: {{key: var, value: 0}}
        - scripted: {{name: test_a}}
        - scripted: {{name: condition, results: [failure, failure, failure, failure, success]}}
        - scripted: {{name: test_b}}
        - scripted: {{name: test_c}}
    """


def test_sequence_with_memory_resumes_at_the_failed_child(
    tmp_path: Path, registry: Registry
) -> None:
    """gtest_sequence.cpp: SequenceWithMemoryTest.Issue_636: ticked until SUCCESS, the
    condition fails four times, yet test_a runs once; five ticks in all."""
    t, runner = build(tmp_path, registry, ISSUE_636.format(kind="sequence_with_memory"))
    statuses = [runner.tick() for _ in range(5)]
    assert statuses == [Status.FAILURE] * 4 + [Status.SUCCESS]
    for name in ("test_a", "test_b", "test_c"):
        assert scripted(t, f"sequence_with_memory/{name}").ticks == 1, name


def test_sequence_restarts_after_a_failure(tmp_path: Path, registry: Registry) -> None:
    """sequence_node.cpp: SequenceNode::tick resets to the first child on FAILURE
    (gtest_sequence.cpp: SimpleSequenceTest.ConditionTurnToFalse leaves every child IDLE):
    the same scenario as Issue_636 on a Sequence ticks test_a five times."""
    t, runner = build(tmp_path, registry, ISSUE_636.format(kind="sequence"))
    assert ticks_until_done(runner) == (Status.FAILURE, 1)
    while runner.tick() != Status.SUCCESS:
        pass
    assert scripted(t, "sequence/test_a").ticks == 5
    assert scripted(t, "sequence/test_b").ticks == 1


def test_sequence_with_memory_resumes_after_a_halt(tmp_path: Path, registry: Registry) -> None:
    """sequence_with_memory_node.cpp: SequenceWithMemory::halt keeps current_child_idx_:
    halted while its second child runs, it resumes there, and the first is not re-ticked."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          sequence_with_memory:
            - scripted: {name: first}
            - running: {name: second, ticks: 5}
        """,
    )
    assert runner.tick() == Status.RUNNING
    runner.halt()
    assert running(t, "sequence_with_memory/second").halts == 1
    assert runner.tick() == Status.RUNNING
    assert scripted(t, "sequence_with_memory/first").ticks == 1
    assert running(t, "sequence_with_memory/second").starts == 2


@pytest.mark.parametrize("kind", ["sequence", "sequence_with_memory"])
def test_memory_sequence_does_not_recheck_a_condition(
    tmp_path: Path, registry: Registry, kind: str
) -> None:
    """gtest_sequence.cpp: SimpleSequenceWithMemoryTest.ConditionTurnToFalse (a Sequence
    also resumes at its RUNNING child, SimpleSequenceTest.ConditionTrue)."""
    t, runner = build(
        tmp_path,
        registry,
        f"""
        root:
          {kind}:
            - scripted: {{name: condition}}
            - running: {{name: action, ticks: 3}}
        """,
    )
    assert runner.tick() == Status.RUNNING
    scripted(t, f"{kind}/condition").results = ["failure"]
    assert runner.tick() == Status.RUNNING
    assert scripted(t, f"{kind}/condition").ticks == 1


def test_complex_sequence_with_memory_conditions_1_to_false(
    tmp_path: Path, registry: Registry
) -> None:
    """gtest_sequence.cpp: ComplexSequenceWithMemoryTest.Conditions1ToFalse."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          sequence_with_memory:
            name: root
            children:
              - sequence_with_memory:
                  name: conditions
                  children: [{scripted: {name: c1}}, {scripted: {name: c2}}]
              - sequence_with_memory:
                  name: actions
                  children: [{running: {name: a1, ticks: 2}}, {running: {name: a2, ticks: 2}}]
        """,
    )
    assert runner.tick() == Status.RUNNING
    assert t.find("root/actions/a1").status == Status.RUNNING
    assert running(t, "root/actions/a2").starts == 0
    scripted(t, "root/conditions/c1").results = ["failure"]
    assert runner.tick() == Status.RUNNING
    assert scripted(t, "root/conditions/c1").ticks == 1


def test_sequence_triple_action(tmp_path: Path, registry: Registry) -> None:
    """gtest_sequence.cpp: SequenceTripleActionTest.TripleAction: the condition is ticked
    once and every action started once."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          sequence:
            - scripted: {name: condition}
            - running: {name: action_1, ticks: 3}
            - succeed: {name: action_2}
            - running: {name: action_3, ticks: 3}
        """,
    )
    assert ticks_until_done(runner) == (Status.SUCCESS, 7)
    assert scripted(t, "sequence/condition").ticks == 1
    assert running(t, "sequence/action_1").starts == 1
    assert running(t, "sequence/action_3").starts == 1


def test_reactive_sequence_condition_turns_false(tmp_path: Path, registry: Registry) -> None:
    """gtest_sequence.cpp: ComplexSequenceTest.ComplexSequenceConditions1ToFalse: the
    reactive sequence re-runs its condition sequence and halts the RUNNING action."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          reactive_sequence:
            name: root
            children:
              - sequence:
                  name: conditions
                  children: [{scripted: {name: c1}}, {scripted: {name: c2}}]
              - running: {name: action_1, ticks: 5}
        """,
    )
    assert runner.tick() == Status.RUNNING
    scripted(t, "root/conditions/c1").results = ["failure"]
    assert runner.tick() == Status.FAILURE
    assert running(t, "root/action_1").halts == 1
    assert scripted(t, "root/conditions/c2").ticks == 1


def test_fallback_does_not_recheck_a_failed_condition(tmp_path: Path, registry: Registry) -> None:
    """gtest_fallback.cpp: SimpleFallbackTest.ConditionChangeWhileRunning."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          fallback:
            - scripted: {name: condition, results: [failure]}
            - running: {name: action, ticks: 3}
        """,
    )
    assert runner.tick() == Status.RUNNING
    scripted(t, "fallback/condition").results = ["success"]
    assert runner.tick() == Status.RUNNING
    assert scripted(t, "fallback/condition").ticks == 1


def test_reactive_fallback_condition_2_to_true(tmp_path: Path, registry: Registry) -> None:
    """gtest_fallback.cpp: ReactiveFallbackTest.Condition2ToTrue: both conditions are
    re-ticked, the second succeeds, the RUNNING action is halted."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          reactive_fallback:
            - scripted: {name: condition_1, results: [failure]}
            - scripted: {name: condition_2, results: [failure]}
            - running: {name: action_1, ticks: 5}
        """,
    )
    assert runner.tick() == Status.RUNNING
    scripted(t, "reactive_fallback/condition_2").results = ["success"]
    assert runner.tick() == Status.SUCCESS
    assert running(t, "reactive_fallback/action_1").halts == 1
    assert scripted(t, "reactive_fallback/condition_1").ticks == 2


def test_complex_fallback_action_1_failed(tmp_path: Path, registry: Registry) -> None:
    """gtest_fallback.cpp: ComplexFallbackWithMemoryTest.Action1Failed: after action_1
    fails, action_2 runs and the failed conditions are not ticked again. One difference, in
    introspection only: py_trees' resuming fallback shows the children it passed as INVALID
    where BT.CPP keeps FAILURE (fallback_conditions, action_1) until the fallback ends."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          fallback:
            name: root
            children:
              - fallback:
                  name: conditions
                  children:
                    - scripted: {name: c1, results: [failure]}
                    - scripted: {name: c2, results: [failure]}
              - fallback:
                  name: actions
                  children:
                    - running: {name: a1, ticks: 2, then: failure}
                    - running: {name: a2, ticks: 5}
        """,
    )
    assert [runner.tick() for _ in range(3)] == [Status.RUNNING] * 3
    assert t.find("root/conditions").status == Status.INVALID  # BT.CPP: FAILURE
    assert running(t, "root/actions/a1").starts == 1
    assert t.find("root/actions/a2").status == Status.RUNNING
    assert scripted(t, "root/conditions/c1").ticks == 1
    assert scripted(t, "root/conditions/c2").ticks == 1


def test_retry_spends_one_tick_per_attempt(tmp_path: Path, registry: Registry) -> None:
    """retry_node.cpp: RetryNode::tick re-ticks a child that failed at once within the same
    tick, so BT.CPP finishes three immediate failures in one tick. Crux's deliberate
    difference (docs/trees.md): one tick per attempt; the attempts agree."""
    t, runner = build(
        tmp_path,
        registry,
        "root: {retry: {attempts: 3, child: {scripted: {name: bad, results: [failure]}}}}",
    )
    assert ticks_until_done(runner) == (Status.FAILURE, 3)
    assert scripted(t, "retry/bad").ticks == 3
