"""Faults and safety (issue 10): per fault type, recovered / aborted safely / unsafe.

One evaluation per row of `FAULTS` (a single fault type each) of `trees/lego_stack_mppe.yaml`
under the oracle at 0 noise, seeds 0..N-1, `--workers` processes (1); every run folder (report.md,
results.json) lands under `--out`, and the table (markdown, for bench/RESULTS.md) on stdout.

    MUJOCO_GL=egl nice -n 10 .venv/bin/python bench/fault_recovery.py --trials 200 --workers 2
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from crux.evaluation.campaign import Evaluation, evaluate
from crux.evaluation.trial import TrialSpec

TREE = "trees/lego_stack_mppe.yaml"
TASK = "lego_stack"
ORACLE = {
    "adapter": "oracle",
    "noise": {"distribution": "gaussian", "trans_mm": 0.0, "rot_deg": 0.0},
}
FAULTS: dict[str, dict[str, Any]] = {
    "perception_dropout": {"type": "perception_dropout", "mode": "no_mask", "probability": 0.5},
    "perception_outlier": {"type": "perception_outlier", "probability": 0.5},
    "camera_dropout": {"type": "camera_dropout", "probability": 0.5},
    "ft_spike (100 N, insertion)": {"type": "ft_spike", "phase": "insertion", "delay": [0, 1],
                                    "force": 100.0},
    "ft_bias_drift (5 N/s, transport)": {"type": "ft_bias_drift", "phase": "transport",
                                         "delay": [0, 2], "rate": 5.0},
    "ft_dropout stale (1 s, insertion)": {"type": "ft_dropout", "phase": "insertion",
                                          "delay": [0, 0.5], "mode": "stale", "duration": 1.0},
    "ft_dropout nan (insertion)": {"type": "ft_dropout", "phase": "insertion", "delay": [0, 0.5],
                                   "mode": "nan", "duration": 0.5},
    "slip (2-5 mm, transport)": {"type": "slip", "phase": "transport", "delay": [0.5, 2]},
    "target_push (1-4 mm, insertion)": {"type": "target_push", "phase": "insertion",
                                        "delay": [0, 0.5]},
    "bad_action nan": {"type": "bad_action", "phase": "insertion", "mode": "nan"},
    "bad_action huge_force": {"type": "bad_action", "phase": "insertion", "mode": "huge_force"},
    "bad_action far_target": {"type": "bad_action", "phase": "insertion", "mode": "far_target"},
}  # fmt: skip


def run_row(
    label: str, fault: dict[str, Any], trials: int, out: Path, workers: int = 1
) -> dict[str, Any]:
    base = TrialSpec(TREE, TASK, seed=0, overrides={"perception": ORACLE, "faults": [fault]})
    command = f"bench/fault_recovery.py --trials {trials} --workers {workers} (row {label!r})"
    ev = Evaluation(base, trials, workers, ORACLE, command, faults=[fault])
    folder = out / label.split(" ")[0] / fault.get("mode", "")
    started = time.perf_counter()
    doc = evaluate(ev, folder)
    counts = doc["summary"]["faults"][fault["type"]]
    return {
        "label": label,
        **counts,
        "unsafe_trials": doc["summary"]["unsafe"],
        "errors": doc["summary"]["errors"],
        "safety_stops": doc["summary"]["safety_stops"],
        "s_per_trial": round((time.perf_counter() - started) / trials, 2),
        "folder": str(folder),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20, help="trials per fault type")
    parser.add_argument("--workers", type=int, default=1, help="worker processes per row")
    parser.add_argument("--out", type=Path, default=Path("runs/bench-faults"))
    parser.add_argument("--only", nargs="*", help="row labels' first word (fault types)")
    args = parser.parse_args()
    rows = []
    for label, fault in FAULTS.items():
        if args.only and label.split(" ")[0] not in args.only:
            continue
        rows.append(run_row(label, fault, args.trials, args.out, args.workers))
        print(json.dumps(rows[-1]), flush=True)
    (args.out / "table.json").write_text(json.dumps(rows, indent=2) + "\n")
    print("\n| fault | trials | injected | recovered | aborted safely | silent failure | unsafe "
          "| safety stops | s/trial |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['label']} | {r['trials']} | {r['injected']} | {r['recovered']} "
              f"| {r['aborted_safely']} | {r['silent_failure']} | {r['unsafe']} "
              f"| {r['safety_stops'] or '-'} | {r['s_per_trial']} |")  # fmt: skip


if __name__ == "__main__":
    main()
