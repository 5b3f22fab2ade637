"""The critical segment, defined once: the shipped trees pass the task's block whole, and the
leaves run with the values the trees hard-coded before (max_steps 150, the peg explored
undamped), so the same seeds give the same trials and episodes."""

from __future__ import annotations

import pytest
from skills_cell import ROOT, task

from behaviours.collection import ExploreInsert
from behaviours.learned import LearnedInsert
from crux.compiler import compile_tree
from skills.critical_segment import CriticalSegment

TREES = {
    "lego_stack": "lego_stack",
    "peg_in_hole": "peg_insert",
    "shelf_stock": "shelf_stock",
    "fan_cover": "fan_cover",
}


@pytest.mark.parametrize("name", sorted(TREES))
def test_the_shipped_trees_pass_the_tasks_segment_whole(name: str) -> None:
    data, spec = task(name)
    assert CriticalSegment.model_validate(data["critical_segment"]) == spec.critical_segment
    for suffix, kind in (("", LearnedInsert), ("_collect", ExploreInsert)):
        file = ROOT / "trees" / f"{TREES[name]}{suffix}.yaml"
        tree = compile_tree(file, task=data, task_file="task.yaml")
        leaves = [leaf for leaf in tree.leaves() if type(leaf) is kind]
        assert leaves, file
        for leaf in leaves:
            c = leaf.config
            assert c.segment == spec.critical_segment
            # the learned insert's timeout and collection's truncation: 150 before and after
            assert (c.max_steps or c.segment.max_steps) == 150
            assert c.damp_press == (name != "peg_in_hole" or suffix == "")
