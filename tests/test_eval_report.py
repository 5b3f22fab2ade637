"""report.md's failure list: causes that differ only in a measured number read as one line."""

from __future__ import annotations

from crux.evaluation.report import grouped_causes


def test_causes_differing_only_in_numbers_are_one_line_with_the_range() -> None:
    causes = {
        "seat/yaw: no opening within 1.0 mm (still 24.9 mm above the goal)": 39,
        "seat/yaw: no opening within 1.0 mm (still 19.5 mm above the goal)": 1,
        "seat/yaw: no opening within 1.0 mm (still 26.1 mm above the goal)": 2,
        "seat/yaw: no opening within 1.5 mm (still 20.0 mm above the goal)": 50,
        "pick2/grasp: nothing between the fingers": 3,
        "pick3/grasp: nothing between the fingers": 4,
    }
    assert grouped_causes(causes) == [
        (50, "seat/yaw: no opening within 1.5 mm (still 20.0 mm above the goal)"),
        (42, "seat/yaw: no opening within 1.0 mm (still 19.5 to 26.1 mm above the goal)"),
        (4, "pick3/grasp: nothing between the fingers"),  # other nodes stay apart
        (3, "pick2/grasp: nothing between the fingers"),
    ]


def test_negative_numbers_and_one_cause_pass_through() -> None:
    causes = {"a: offset -2.5 mm": 1, "a: offset 1.0 mm": 1, "b: still RUNNING after 1800 ticks": 7}
    assert grouped_causes(causes) == [
        (7, "b: still RUNNING after 1800 ticks"),
        (2, "a: offset -2.5 to 1.0 mm"),
    ]
