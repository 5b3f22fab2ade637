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

import py_trees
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
    """retry_node.cpp: RetryNode::tick, in a tree built by the factory (requiresWakeUp),
    returns RUNNING after a child that failed at once and re-ticks the root at once, with no
    time passing; outside a tree (its RetryTest) it loops within one tick. Crux: one tick,
    one control period, per attempt (docs/trees.md, Retry and repeat); the attempts agree."""
    t, runner = build(
        tmp_path,
        registry,
        "root: {retry: {attempts: 3, child: {scripted: {name: bad, results: [failure]}}}}",
    )
    assert ticks_until_done(runner) == (Status.FAILURE, 3)
    assert scripted(t, "retry/bad").ticks == 3


# -- issue 29: the control nodes, decorators and scripts BT.CPP 4 has ----------------------


def board_set(key: str, value: object) -> None:
    """BT.CPP's `blackboard->set` between ticks (the Runner starts from an empty board)."""
    py_trees.blackboard.Blackboard.set(f"/{key}", value)


def counts(tree: CompiledTree, *paths: str) -> list[int]:
    return [scripted(tree, p).ticks for p in paths]


IF_THEN_ELSE = """
    root:
      if_then_else:
        - scripted: {{name: condition, results: [{condition}]}}
        - scripted: {{name: test_a, results: [{a}]}}
        {else_branch}
    """


@pytest.mark.parametrize(
    ("condition", "a", "b", "children", "expected", "ticked"),
    [
        ("success", "success", "success", 3, Status.SUCCESS, [1, 0]),  # ConditionTrue_ThenBranch
        ("failure", "success", "success", 3, Status.SUCCESS, [0, 1]),  # ConditionFalse_ElseBranch
        ("failure", "success", "success", 2, Status.FAILURE, [0]),  # ..._TwoChildren_ReturnsFailure
        ("success", "failure", "success", 3, Status.FAILURE, [1, 0]),  # ThenBranchFails
        ("failure", "success", "failure", 3, Status.FAILURE, [0, 1]),  # ElseBranchFails
    ],
)
def test_if_then_else_branches(
    tmp_path: Path,
    registry: Registry,
    condition: str,
    a: str,
    b: str,
    children: int,
    expected: Status,
    ticked: list[int],
) -> None:
    """gtest_if_then_else.cpp: IfThenElseTest.ConditionTrue_ThenBranch,
    ConditionFalse_ElseBranch, ConditionFalse_TwoChildren_ReturnsFailure, ThenBranchFails,
    ElseBranchFails."""
    else_branch = f"- scripted: {{name: test_b, results: [{b}]}}" if children == 3 else ""
    text = IF_THEN_ELSE.format(condition=condition, a=a, else_branch=else_branch)
    t, runner = build(tmp_path, registry, text)
    assert ticks_until_done(runner) == (expected, 1)
    paths = ["if_then_else/test_a", "if_then_else/test_b"][: children - 1]
    assert counts(t, *paths) == ticked


def test_if_then_else_condition_running(tmp_path: Path, registry: Registry) -> None:
    """gtest_if_then_else.cpp: IfThenElseTest.ConditionRunning: RUNNING while the condition
    runs, then the then-branch. Also (if_then_else_node.cpp: child_idx_) the chosen branch
    runs to its end without the condition being ticked again."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          if_then_else:
            - scripted: {name: condition, results: [running, success, failure]}
            - running: {name: test_a, ticks: 2}
            - scripted: {name: test_b}
        """,
    )
    assert runner.tick() == Status.RUNNING
    assert running(t, "if_then_else/test_a").starts == 0
    assert ticks_until_done(runner) == (Status.SUCCESS, 3)
    assert scripted(t, "if_then_else/condition").ticks == 2
    assert running(t, "if_then_else/test_a").starts == 1
    assert scripted(t, "if_then_else/test_b").ticks == 0


def test_if_then_else_halt(tmp_path: Path, registry: Registry) -> None:
    """gtest_if_then_else.cpp: IfThenElseTest.HaltBehavior: halted while the branch runs,
    the next tick decides again from the condition."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          if_then_else:
            - scripted: {name: condition}
            - running: {name: test_a, ticks: 3}
            - scripted: {name: test_b}
        """,
    )
    assert runner.tick() == Status.RUNNING
    runner.halt()
    assert running(t, "if_then_else/test_a").halts == 1
    assert ticks_until_done(runner) == (Status.SUCCESS, 4)
    assert scripted(t, "if_then_else/condition").ticks == 2
    assert running(t, "if_then_else/test_a").starts == 2


WHILE_DO_ELSE = """
    root:
      while_do_else:
        - scripted: {{name: condition, results: [{condition}]}}
        - running: {{name: test_a, ticks: {ticks}, then: {a}}}
        {else_branch}
    """


@pytest.mark.parametrize(
    ("condition", "a", "b", "children", "expected", "started"),
    [
        ("success", "success", "success", 3, Status.SUCCESS, [1, 0]),  # ConditionTrue_DoBranch
        ("failure", "success", "success", 3, Status.SUCCESS, [0, 1]),  # ConditionFalse_ElseBranch
        ("failure", "success", "success", 2, Status.FAILURE, [0]),  # ..._TwoChildren_ReturnsFailure
        ("success", "failure", "success", 3, Status.FAILURE, [1, 0]),  # DoBranchFails
        ("failure", "success", "failure", 3, Status.FAILURE, [0, 1]),  # ElseBranchFails
    ],
)
def test_while_do_else_branches(
    tmp_path: Path,
    registry: Registry,
    condition: str,
    a: str,
    b: str,
    children: int,
    expected: Status,
    started: list[int],
) -> None:
    """gtest_while_do_else.cpp: WhileDoElseTest.ConditionTrue_DoBranch,
    ConditionFalse_ElseBranch, ConditionFalse_TwoChildren_ReturnsFailure, DoBranchFails,
    ElseBranchFails."""
    else_branch = f"- running: {{name: test_b, ticks: 0, then: {b}}}" if children == 3 else ""
    text = WHILE_DO_ELSE.format(condition=condition, a=a, ticks=0, else_branch=else_branch)
    t, runner = build(tmp_path, registry, text)
    assert ticks_until_done(runner) == (expected, 1)
    paths = ["while_do_else/test_a", "while_do_else/test_b"][: children - 1]
    assert [running(t, p).starts for p in paths] == started


@pytest.mark.parametrize(("first", "then"), [("failure", "success"), ("success", "failure")])
def test_while_do_else_condition_changes(
    tmp_path: Path, registry: Registry, first: str, then: str
) -> None:
    """gtest_while_do_else.cpp: WhileDoElseTest.ConditionChanges_HaltsElse and
    ConditionChanges_HaltsDo, with the branch still RUNNING when the condition turns
    (while_do_else_node.cpp: haltChild): the condition is ticked on every tick, and the
    branch it no longer chooses is halted."""
    t, runner = build(
        tmp_path,
        registry,
        f"""
        root:
          while_do_else:
            - scripted: {{name: condition, results: [{first}, {then}]}}
            - running: {{name: test_a, ticks: 3}}
            - running: {{name: test_b, ticks: 3}}
        """,
    )
    assert runner.tick() == Status.RUNNING
    assert runner.tick() == Status.RUNNING
    was, now = ("test_b", "test_a") if first == "failure" else ("test_a", "test_b")
    assert running(t, f"while_do_else/{was}").halts == 1
    assert t.find(f"while_do_else/{now}").status == Status.RUNNING
    assert scripted(t, "while_do_else/condition").ticks == 2


def test_while_do_else_condition_running(tmp_path: Path, registry: Registry) -> None:
    """gtest_while_do_else.cpp: WhileDoElseTest.ConditionRunning: a RUNNING condition
    returns RUNNING and ticks no branch."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          while_do_else:
            - scripted: {name: condition, results: [running, success]}
            - scripted: {name: test_a}
            - scripted: {name: test_b}
        """,
    )
    assert runner.tick() == Status.RUNNING
    assert counts(t, "while_do_else/test_a", "while_do_else/test_b") == [0, 0]
    assert runner.tick() == Status.SUCCESS
    assert counts(t, "while_do_else/test_a", "while_do_else/test_b") == [1, 0]


SWITCH = """
    root:
      switch:
        name: simple_switch
        variable: my_var
        cases: [1, 42, 666]
        children:
          - running: {name: action_1, ticks: 3}
          - running: {name: action_42, ticks: 3}
          - running: {name: action_666, ticks: 3}
          - running: {name: action_default, ticks: 3}
    """
ACTIONS = ("action_1", "action_42", "action_666", "action_default")


def switch_statuses(tree: CompiledTree) -> list[Status]:
    return [tree.find(f"simple_switch/{a}").status for a in ACTIONS]


@pytest.mark.parametrize(
    ("value", "chosen"),
    [(None, 3), (1, 0), (42, 1), (42.0, 1), ("none", 3), ("42", 3), (True, 3)],
)
def test_switch_case(tmp_path: Path, registry: Registry, value: object, chosen: int) -> None:
    """gtest_switch.cpp: SwitchTest.DefaultCase (variable not set), Case1, Case2, CaseNone.
    A deliberate difference: cases match by value and kind (42.0 matches 42; the text "42"
    and `true` do not), where BT.CPP compares the text."""
    t, runner = build(tmp_path, registry, SWITCH)
    if value is not None:
        board_set("my_var", value)
    assert runner.tick() == Status.RUNNING
    expected = [Status.INVALID] * 4
    expected[chosen] = Status.RUNNING
    assert switch_statuses(t) == expected
    assert ticks_until_done(runner) == (Status.SUCCESS, 3)


@pytest.mark.parametrize(("then", "chosen"), [("", 3), (42, 1)])
def test_switch_changes_case(tmp_path: Path, registry: Registry, then: object, chosen: int) -> None:
    """gtest_switch.cpp: SwitchTest.CaseSwitchToDefault and CaseSwitchToAction2: the
    variable is read on each tick; the child RUNNING for the old case is halted."""
    t, runner = build(tmp_path, registry, SWITCH)
    board_set("my_var", 1)
    assert runner.tick() == Status.RUNNING
    assert runner.tick() == Status.RUNNING
    board_set("my_var", then)
    assert runner.tick() == Status.RUNNING
    assert running(t, "simple_switch/action_1").halts == 1
    expected = [Status.INVALID] * 4
    expected[chosen] = Status.RUNNING
    assert switch_statuses(t) == expected
    assert ticks_until_done(runner) == (Status.SUCCESS, 3)


def test_switch_action_failure(tmp_path: Path, registry: Registry) -> None:
    """gtest_switch.cpp: SwitchTest.ActionFailure: the chosen child's FAILURE is the
    switch's."""
    t, runner = build(tmp_path, registry, SWITCH.replace("ticks: 3}", "ticks: 1, then: failure}"))
    board_set("my_var", 1)
    assert ticks_until_done(runner) == (Status.FAILURE, 2)
    assert running(t, "simple_switch/action_42").starts == 0


TRY_CATCH = """
    root:
      try_catch:
        catch_on_halt: {on_halt}
        children:
          {tries}
          - {catch}
    """


def try_catch(
    tmp_path: Path, registry: Registry, tries: list[str], catch: str, on_halt: bool = False
) -> tuple[CompiledTree, Runner]:
    rows = "\n          ".join(f"- {t}" for t in tries)
    text = TRY_CATCH.format(tries=rows, catch=catch, on_halt=str(on_halt).lower())
    return build(tmp_path, registry, text)


@pytest.mark.parametrize(
    ("results", "catch", "expected", "ticked"),
    [
        (["success", "success"], "success", Status.SUCCESS, [1, 1, 0]),  # AllTryChildrenSucceed
        (["failure", "success"], "success", Status.FAILURE, [1, 0, 1]),  # FirstChildFails_...
        (["success", "failure"], "success", Status.FAILURE, [1, 1, 1]),  # SecondChildFails_...
        (["success", "failure"], "failure", Status.FAILURE, [1, 1, 1]),  # CatchReturnsFailure_...
        (["success"], "success", Status.SUCCESS, [1, 0]),  # SingleTryChild_Success
    ],
)
def test_try_catch(
    tmp_path: Path,
    registry: Registry,
    results: list[str],
    catch: str,
    expected: Status,
    ticked: list[int],
) -> None:
    """gtest_try_catch.cpp: TryCatchTest.AllTryChildrenSucceed, FirstChildFails_CatchExecuted,
    SecondChildFails_CatchExecuted, CatchReturnsFailure_NodeStillReturnsFAILURE,
    CatchReturnsSuccess_NodeStillReturnsFAILURE, SingleTryChild_Success: the catch runs in
    the tick a try child fails, and the node fails whatever the catch returns."""
    tries = [f"scripted: {{name: try_{i}, results: [{r}]}}" for i, r in enumerate(results)]
    t, runner = try_catch(
        tmp_path, registry, tries, f"scripted: {{name: catch, results: [{catch}]}}"
    )
    assert ticks_until_done(runner) == (expected, 1)
    paths = [f"try_catch/try_{i}" for i in range(len(results))] + ["try_catch/catch"]
    assert counts(t, *paths) == ticked


def test_try_catch_running_children(tmp_path: Path, registry: Registry) -> None:
    """gtest_try_catch.cpp: TryCatchTest.TryChildRunning (the catch never runs) and
    CatchChildRunning (RUNNING while the catch runs, then FAILURE)."""
    t, runner = try_catch(
        tmp_path, registry, ["running: {name: try, ticks: 1}"], "scripted: {name: catch}"
    )
    assert ticks_until_done(runner) == (Status.SUCCESS, 2)
    assert scripted(t, "try_catch/catch").ticks == 0
    t, runner = try_catch(
        tmp_path, registry, ["fail: {name: try}"], "running: {name: catch, ticks: 1}"
    )
    assert runner.tick() == Status.RUNNING
    assert ticks_until_done(runner) == (Status.FAILURE, 1)


def test_try_catch_re_executes(tmp_path: Path, registry: Registry) -> None:
    """gtest_try_catch.cpp: TryCatchTest.ReExecuteAfterSuccess and ReExecuteAfterFailure:
    each run starts again from the first try child."""
    t, runner = try_catch(
        tmp_path,
        registry,
        ["scripted: {name: a}", "scripted: {name: b, results: [failure, success]}"],
        "scripted: {name: catch}",
    )
    assert runner.tick() == Status.FAILURE
    assert runner.tick() == Status.SUCCESS
    assert counts(t, "try_catch/a", "try_catch/b", "try_catch/catch") == [2, 2, 1]


@pytest.mark.parametrize(("on_halt", "catches"), [(False, 0), (True, 1)])
def test_try_catch_on_halt(tmp_path: Path, registry: Registry, on_halt: bool, catches: int) -> None:
    """gtest_try_catch.cpp: TryCatchTest.CatchOnHalt_Disabled and CatchOnHalt_Enabled: a
    halt during the try block runs the catch once only with `catch_on_halt`."""
    t, runner = try_catch(
        tmp_path,
        registry,
        ["running: {name: try, ticks: 100}"],
        "scripted: {name: catch}",
        on_halt=on_halt,
    )
    assert runner.tick() == Status.RUNNING
    runner.halt()
    assert running(t, "try_catch/try").halts == 1
    assert scripted(t, "try_catch/catch").ticks == catches


def test_try_catch_on_halt_not_in_catch(tmp_path: Path, registry: Registry) -> None:
    """gtest_try_catch.cpp: TryCatchTest.CatchOnHalt_NotTriggeredWhenAlreadyInCatch: halted
    while the catch runs, the catch is halted, not ticked again."""
    t, runner = try_catch(
        tmp_path, registry, ["fail: {name: try}"], "running: {name: catch, ticks: 100}", True
    )
    assert runner.tick() == Status.RUNNING
    runner.halt()
    catch = running(t, "try_catch/catch")
    assert (catch.starts, catch.halts) == (1, 1)


def test_try_catch_async_catch_inside_sequence(tmp_path: Path, registry: Registry) -> None:
    """gtest_try_catch.cpp: TryCatchTest.AsyncCatchCompletesInsideSequence."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          sequence:
            - try_catch:
                - fail: {name: try}
                - scripted:
                    name: cleanup
                    results: [running, running, running, running, running, success]
            - scripted: {name: test_a}
        """,
    )
    for i in range(5):
        assert runner.tick() == Status.RUNNING
        assert scripted(t, "sequence/try_catch/cleanup").ticks == i + 1
    assert runner.tick() == Status.FAILURE
    assert scripted(t, "sequence/try_catch/cleanup").ticks == 6
    assert scripted(t, "sequence/test_a").ticks == 0


def test_try_catch_many_try_children(tmp_path: Path, registry: Registry) -> None:
    """gtest_try_catch.cpp: TryCatchTest.ManyTryChildren_ThirdFails."""
    tries = [
        f"scripted: {{name: t{i}, results: [{'failure' if i == 3 else 'success'}]}}"
        for i in range(1, 6)
    ]
    t, runner = try_catch(tmp_path, registry, tries, "scripted: {name: catch}")
    assert runner.tick() == Status.FAILURE
    assert counts(t, *[f"try_catch/t{i}" for i in range(1, 6)], "try_catch/catch") == [
        1,
        1,
        1,
        0,
        0,
        1,
    ]


def test_async_sequence_in_reactive_sequence(tmp_path: Path, registry: Registry) -> None:
    """gtest_reactive.cpp: Reactive.RunningChildren: the async sequence gives each child its
    own tick, so the reactive sequence re-ticks its first child three times."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          reactive_sequence:
            - sequence:
                name: first
                children: [{scripted: {name: a}}, {scripted: {name: b}}, {scripted: {name: c}}]
            - async_sequence:
                name: second
                children: [{scripted: {name: d}}, {scripted: {name: e}}, {scripted: {name: f}}]
        """,
    )
    assert ticks_until_done(runner) == (Status.SUCCESS, 3)
    paths = [f"reactive_sequence/first/{n}" for n in "abc"]
    assert counts(t, *paths) == [3, 3, 3]
    paths = [f"reactive_sequence/second/{n}" for n in "def"]
    assert counts(t, *paths) == [1, 1, 1]


def test_retry_a(tmp_path: Path, registry: Registry) -> None:
    """gtest_decorator.cpp: RetryTest.RetryTestA: three failed attempts fail; a success at
    the first attempt succeeds. Crux spends one tick per attempt (docs/trees.md)."""
    t, runner = build(
        tmp_path,
        registry,
        "root: {retry: {attempts: 3, child: {scripted: {name: action, results: [failure]}}}}",
    )
    assert ticks_until_done(runner) == (Status.FAILURE, 3)
    assert scripted(t, "retry/action").ticks == 3
    scripted(t, "retry/action").results = ["success"]
    assert ticks_until_done(runner) == (Status.SUCCESS, 1)
    assert scripted(t, "retry/action").ticks == 4


def test_repeat_a(tmp_path: Path, registry: Registry) -> None:
    """gtest_decorator.cpp: RepeatTest.RepeatTestA (and RepeatTestAsync): a failure fails at
    once; three successes succeed, one tick per cycle."""
    t, runner = build(
        tmp_path,
        registry,
        "root: {repeat: {times: 3, child: {scripted: {name: action, results: [failure]}}}}",
    )
    assert ticks_until_done(runner) == (Status.FAILURE, 1)
    scripted(t, "repeat/action").results = ["success"]
    assert ticks_until_done(runner) == (Status.SUCCESS, 3)
    assert scripted(t, "repeat/action").ticks == 4


def test_retry_and_repeat_forever(tmp_path: Path, registry: Registry) -> None:
    """gtest_reactive.cpp: Reactive.Issue587 (RetryUntilSuccessful num_attempts="-1" with
    _skipIf and _onSuccess): `attempts: forever`; the precondition skips it once the script
    has set `test`, so test_a runs once while the second retry spends its five attempts."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          sequence:
            - script: {code: "{test} := false"}
            - reactive_sequence:
                - precondition:
                    when: "!{test}"
                    otherwise: success
                    child:
                      retry:
                        attempts: forever
                        child:
                          sequence:
                            - scripted: {name: test_a}
                            - script: {code: "{test} = true"}
                - retry: {name: retry_2, attempts: 5, child: {fail: {name: failure_2}}}
        """,
    )
    assert ticks_until_done(runner) == (Status.FAILURE, 5)
    assert scripted(t, "sequence/reactive_sequence/precondition/retry/sequence/test_a").ticks == 1
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          repeat:
            times: forever
            child: {scripted: {name: action, results: [success]}}
        """,
    )
    for _ in range(20):
        assert runner.tick() == Status.RUNNING
    scripted(t, "repeat/action").results = ["failure"]
    assert runner.tick() == Status.FAILURE


def test_run_once(tmp_path: Path, registry: Registry) -> None:
    """gtest_decorator.cpp: Decorator.RunOnce: five runs of the sequence tick test_a once
    (after it, run_once stands for BT.CPP's SKIPPED with `then: success`)."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          sequence:
            - run_once: {child: {scripted: {name: test_a}}}
            - scripted: {name: test_b}
        """,
    )
    for _ in range(5):
        assert ticks_until_done(runner) == (Status.SUCCESS, 1)
    assert counts(t, "sequence/run_once/test_a", "sequence/test_b") == [1, 5]


def test_run_once_then_same(tmp_path: Path, registry: Registry) -> None:
    """run_once_node.h: then_skip=false returns the child's status forever."""
    t, runner = build(
        tmp_path,
        registry,
        "root: {run_once: {then: same, child: {scripted: {name: a, results: [failure, success]}}}}",
    )
    assert [runner.tick() for _ in range(3)] == [Status.FAILURE] * 3
    assert scripted(t, "run_once/a").ticks == 1


def test_delay(tmp_path: Path, registry: Registry) -> None:
    """gtest_decorator.cpp: Decorator.DelayWithXML (delay_msec 100): RUNNING for the delay,
    in tree time (10 Hz: two ticks), then the child succeeds."""
    t, runner = build(
        tmp_path, registry, "root: {delay: {seconds: 0.2, child: {scripted: {name: ok}}}}"
    )
    assert [runner.tick() for _ in range(2)] == [Status.RUNNING] * 2
    assert scripted(t, "delay/ok").ticks == 0
    assert runner.tick() == Status.SUCCESS
    assert runner.context.now() == pytest.approx(0.2)


@pytest.mark.parametrize(
    ("kind", "child", "expected"),
    [
        ("force_failure", "success", Status.FAILURE),  # ForceFailure_ChildSuccess
        ("force_failure", "failure", Status.FAILURE),  # ForceFailure_ChildFailure
        ("force_success", "failure", Status.SUCCESS),  # ForceSuccess_ChildFailure
        ("force_success", "success", Status.SUCCESS),  # ForceSuccess_ChildSuccess
        ("force_success", "running", Status.RUNNING),  # force_success_node.h: RUNNING stays
    ],
)
def test_force(tmp_path: Path, registry: Registry, kind: str, child: str, expected: Status) -> None:
    """gtest_decorator.cpp: Decorator.ForceFailure_ChildSuccess, ForceFailure_ChildFailure,
    ForceSuccess_ChildFailure, ForceSuccess_ChildSuccess."""
    _t, runner = build(
        tmp_path, registry, f"root: {{{kind}: {{child: {{scripted: {{results: [{child}]}}}}}}}}"
    )
    assert runner.tick() == expected


def test_keep_running_until_failure(tmp_path: Path, registry: Registry) -> None:
    """gtest_decorator.cpp: Decorator.KeepRunningUntilFailure."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          keep_running_until_failure:
            child: {scripted: {name: action, results: [success, success, failure]}}
        """,
    )
    assert [runner.tick() for _ in range(3)] == [Status.RUNNING, Status.RUNNING, Status.FAILURE]
    assert scripted(t, "keep_running_until_failure/action").ticks == 3


def test_precondition_integers(tmp_path: Path, registry: Registry) -> None:
    """gtest_preconditions.cpp: PreconditionsDecorator.Integers."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          sequence:
            - script: {code: "{A} := 1; {B} := 1; {C} := 3"}
            - precondition: {when: "{A} == {B}", child: {scripted: {name: test_a}}}
            - precondition:
                when: "{A} == {C}"
                otherwise: success
                child: {scripted: {name: test_b}}
            - precondition: {when: "{A} != {C}", child: {scripted: {name: test_c}}}
        """,
    )
    assert ticks_until_done(runner) == (Status.SUCCESS, 1)
    paths = [f"sequence/precondition_{i}/test_{n}" for i, n in zip((1, 2, 3), "abc", strict=True)]
    assert counts(t, *paths) == [1, 0, 1]


def keep_running_while(key: str) -> str:
    """BT.CPP's `<KeepRunning _while="KEY==0"/>`: RUNNING while KEY is 0; when it is not,
    BT.CPP's SKIPPED, which the enclosing sequence passes over: here the else branch."""
    return (
        f'{{while_do_else: [{{script_condition: {{code: "{{{key}}} == 0"}}}}, '
        f"{{running: {{name: keep_{key}, ticks: 1000}}}}, succeed]}}"
    )


def test_precondition_checks_once(tmp_path: Path, registry: Registry) -> None:
    """gtest_preconditions.cpp: PreconditionsDecorator.ChecksConditionOnce: the condition is
    not re-checked while the child runs."""
    _t, runner = build(
        tmp_path,
        registry,
        f"""
        root:
          sequence:
            - script: {{code: "{{A}} := 0; {{B}} := 0"}}
            - precondition:
                when: " {{A}} == 0 "
                otherwise: failure
                child: {keep_running_while("B")}
        """,
    )
    assert runner.tick() == Status.RUNNING
    board_set("A", 1)
    assert runner.tick() == Status.RUNNING
    board_set("B", 1)
    assert runner.tick() == Status.SUCCESS


def test_precondition_runs_children_again(tmp_path: Path, registry: Registry) -> None:
    """gtest_preconditions.cpp: PreconditionsDecorator.CanRunChildrenMultipleTimes: inside
    a repeat the condition is evaluated afresh each cycle. One difference, the repeat's
    timing (docs/trees.md): BT.CPP starts the next cycle in the tick the RUNNING child
    finished, so the second cycle reads A = 1 and skips test_a (2 runs, SUCCESS in the third
    tick); Crux starts it in the next tick, after A is back at 0 (3 runs, the fourth)."""
    t, runner = build(
        tmp_path,
        registry,
        f"""
        root:
          sequence:
            - script: {{code: "{{A}} := 0; {{B}} := 0; {{C}} := 1"}}
            - repeat:
                times: 3
                child:
                  sequence:
                    - precondition:
                        when: " {{A}} == 0 "
                        otherwise: success
                        child: {{scripted: {{name: test_a}}}}
                    - {keep_running_while("C")}
                    - {keep_running_while("B")}
        """,
    )
    test_a = "sequence/repeat/sequence/precondition/test_a"
    assert runner.tick() == Status.RUNNING
    assert scripted(t, test_a).ticks == 1
    board_set("A", 1)
    board_set("B", 1)
    board_set("C", 0)
    assert runner.tick() == Status.RUNNING
    assert scripted(t, test_a).ticks == 1
    board_set("A", 0)
    board_set("C", 1)
    assert ticks_until_done(runner) == (Status.SUCCESS, 2)
    assert scripted(t, test_a).ticks == 3


def test_skip_if_in_a_sequence(tmp_path: Path, registry: Registry) -> None:
    """gtest_skipping.cpp: SkippingLogic.Sequence (`_skipIf="A==1"` on TestA): the skipped
    node is a precondition whose `otherwise` lets the sequence go on (success); its reason
    says it was skipped. SkippingLogic.SkipAll's all-SKIPPED sequence has no counterpart:
    py_trees has no SKIPPED status, so such a sequence succeeds."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          sequence:
            - script: {code: "{A} := 1"}
            - precondition:
                when: "!({A} == 1)"
                otherwise: success
                child: {scripted: {name: test_a}}
            - scripted: {name: test_b}
        """,
    )
    assert ticks_until_done(runner) == (Status.SUCCESS, 1)
    assert counts(t, "sequence/precondition/test_a", "sequence/test_b") == [0, 1]
    assert t.find("sequence/precondition").feedback_message == "skipped: '!({A} == 1)' is false"


def test_script_condition(tmp_path: Path, registry: Registry) -> None:
    """actions/script_condition.h: ScriptCondition returns SUCCESS when the code is true,
    FAILURE when false; Crux's reason names the values it read."""
    t, runner = build(
        tmp_path,
        registry,
        """
        root:
          sequence:
            - set: {key: attempts, value: 3}
            - script_condition: {name: few, code: "{attempts} < 3"}
        """,
    )
    assert runner.tick() == Status.FAILURE
    assert runner.failure is not None
    assert runner.failure.path == "sequence/few"
    assert runner.failure.reason == "'{attempts} < 3' is false ({attempts} = 3)"
