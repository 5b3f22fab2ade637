"""report.md's failure list: causes that differ only in a measured number read as one line;
at more than REPORT_TRIALS trials it lists only the misses, and trials.csv holds every trial."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from crux.evaluation.report import (
    REPORT_TRIALS,
    grouped_causes,
    loop_line,
    summarise,
    write_report,
    write_rows,
)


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
        (92, "seat/yaw: no opening within 1.0 to 1.5 mm (still 19.5 to 26.1 mm above the goal)"),
        (4, "pick3/grasp: nothing between the fingers"),  # other nodes stay apart
        (3, "pick2/grasp: nothing between the fingers"),
    ]


def test_every_number_of_one_nodes_cause_is_a_range_the_reasons_own_ranges_too() -> None:
    """The tare's reason carries the measured rate and its own range: 100 trials, one line."""
    why = "F/T bias drifting {} N/s in free space (> 1.5 N/s; the tare took {} N off): check"
    causes = {
        f"mppe/place/insert/tare_free: {why.format(rate, took)}": n
        for rate, took, n in (("4.92", "9.4 to 17.0", 40), ("5.24", "7.0 to 14.3", 30),
                              ("4.80", "21.0", 29), ("5.00", "12.0 to 12.5", 1))
    }  # fmt: skip
    causes["mppe/place/seat/tare_free: " + why.format("5.60", "3.0")] = 2
    assert grouped_causes(causes) == [
        (100, "mppe/place/insert/tare_free: " + why.format("4.80 to 5.24", "7.0 to 21.0")),
        (2, "mppe/place/seat/tare_free: " + why.format("5.60", "3.0")),
    ]


def test_negative_numbers_and_one_cause_pass_through() -> None:
    causes = {"a: offset -2.5 mm": 1, "a: offset 1.0 mm": 1, "b: still RUNNING after 1800 ticks": 7}
    assert grouped_causes(causes) == [
        (7, "b: still RUNNING after 1800 ticks"),
        (2, "a: offset -2.5 to 1.0 mm"),
    ]


def _row(i: int, success: bool) -> dict[str, Any]:
    """A trial row with the fields `TrialResult.row()` writes that the report reads."""
    return {
        "index": i, "seed": 100 + i, "outcome": "success" if success else "failure",
        "success": success, "partial": False, "depth_residual_mm": 0.1, "xy_error_mm": 0.4,
        "yaw_error_deg": 0.2, "tilt_deg": 0.1, "max_force_n": 12.0, "max_torque_nm": 0.3,
        "cycle_time_s": 20.0, "ticks": 300, "failed_node": None if success else "mppe/insert",
        "failure_reason": None if success else f"still {i / 10:.1f} mm above the goal",
        "pick_start": [0.4, 0.0, 0.02], "safety_stop": None, "faults": [], "unsafe": None,
    }  # fmt: skip


def _report(rows: list[dict[str, Any]], out: Path, variant: str | None = None) -> str:
    doc = {"tree": "trees/t.yaml", "task": "t", "params": {}, "seed": 100, "trials": len(rows),
           "max_ticks": 1800, "perception": None, "command": "crux eval", "rows": rows,
           "timing": {"wall_s": 1.0, "workers": 1, "machine": "m"},
           "summary": summarise(rows, []), "variant": variant}  # fmt: skip
    write_rows(rows, out)
    return write_report(doc, [], out).read_text()


def test_a_large_run_lists_its_misses_in_the_report_and_every_trial_in_trials_csv(
    tmp_path: Path,
) -> None:
    rows = [_row(i, success=i % 7 != 3) for i in range(REPORT_TRIALS + 150)]
    misses = [r["index"] for r in rows if not r["success"]]
    report = _report(rows, tmp_path)
    listed = [line for line in report.splitlines() if line.startswith("| ") and "seed" not in line]
    listed = [line for line in listed if line.split(" | ")[0].lstrip("| ").isdigit()]
    assert [int(line.split(" | ")[0].lstrip("| ")) for line in listed] == misses
    assert f"{len(rows)} trials: the table lists the {len(misses)} that did not succeed" in report
    with (tmp_path / "trials.csv").open() as f:
        table = list(csv.DictReader(f))
    assert [int(r["seed"]) for r in table] == [r["seed"] for r in rows]
    assert table[3]["pick_start"] == "[0.4, 0.0, 0.02]"  # lists as JSON, not Python repr


def test_a_small_run_lists_every_trial(tmp_path: Path) -> None:
    rows = [_row(i, success=i % 2 == 0) for i in range(10)]
    report = _report(rows, tmp_path)
    assert "that did not succeed" not in report
    assert all(f"| {i} | {100 + i} |" in report for i in range(10))


def test_the_variant_is_named_only_when_there_is_one(tmp_path: Path) -> None:
    rows = [_row(0, success=True)]
    assert "- tree: `trees/t.yaml`, task: `t`, params: `{}`" in _report(rows, tmp_path)
    named = _report(rows, tmp_path, variant="round_peg")
    assert "- tree: `trees/t.yaml`, task: `t`, variant: `round_peg`, params: `{}`" in named


def _loop(p99_ms: float, error_mm: float) -> dict[str, Any]:
    """FR3Robot.loop_report's shape (fr3/robot.py LoopStats.summary)."""
    return {
        "cycles": 1000,
        "period_ms": {"p50": 1.0, "p99": p99_ms, "max": 2 * p99_ms},
        "compute_ms": {"p50": 0.2, "p99": 0.4, "max": 0.9},
        "tracking_moving_mm": {"p50": error_mm, "p99": 3 * error_mm, "max": 4 * error_mm},
        "tracking_still_mm": {"p50": 0.1234, "p99": 0.5, "max": 2.0},
        "tracking_force_mm": {"p50": math.nan, "p99": math.nan, "max": math.nan},  # no contact
    }


def test_a_hardware_backend_reports_its_loop_jitter_and_tracking_error(tmp_path: Path) -> None:
    rows = [_row(i, success=True) | {"loop": _loop(1.1 + i, 2.0 + i)} for i in range(3)]
    s = summarise(rows, [])
    assert s["loop"] == {
        "trials": 3,
        "cycles": 3000,
        "period_ms": {"p50": 1.0, "p99": 3.1, "max": 6.2},  # the worst trial's tail
        "compute_ms": {"p50": 0.2, "p99": 0.4, "max": 0.9},
        "tracking_moving_mm": {"p50": 3.0, "p99": 12.0, "max": 16.0},  # the median trial's p50
        "tracking_still_mm": {"p50": 0.1234, "p99": 0.5, "max": 2.0},
        "tracking_force_mm": {"p50": None, "p99": None, "max": None},
    }
    doc_rows = [r | {"loop": None} for r in rows]  # the simulated cell: no section, no key
    assert "loop" not in summarise(doc_rows, [])
    report = _report(rows, tmp_path)
    assert "## The FR3 backend's 1 kHz loop" in report
    assert "| cycle period, ms (jitter) | 1.00 | 3.10 | 6.20 |" in report
    assert (
        "| tracking error, reference moving (the law's lag), mm | 3.00 | 12.00 | 16.00 |" in report
    )
    assert (
        "| tracking error, reference still (settled, holding), mm | 0.12 | 0.50 | 2.00 |" in report
    )
    assert "| tracking error in force mode (impedance axes), mm | - | - | - |" in report
    assert "the compliant law lags it by design" in report
    # crux run's line: the report's precision, each kind named
    assert loop_line(rows[0]["loop"]) == (
        "1 kHz loop: 1000 cycles, period p50 1.00 / p99 1.10 / max 2.20 ms; tracking error "
        "p50 / max: reference moving (the law's lag) 2.00 / 8.00 mm, still 0.12 / 2.00 mm, "
        "force mode - / - mm"
    )
    earlier = [
        r | {"loop": {k: v for k, v in r["loop"].items() if "tracking" not in k}} for r in rows
    ]
    assert "tracking error" not in _report(earlier, tmp_path)  # a run before the split
    assert "1 kHz loop" not in _report(doc_rows, tmp_path)
