"""The Q-success check of a shipped policy on episodes it never trained on: thresholds and the
ensemble veto picked on one half (`calibration_split`), precision / recall on the other.

Run: .venv/bin/python bench/q_success_split.py policies/lego_stack data/lego_p06_fresh
(the dataset: `crux collect` with seeds the policy's own dataset did not use, e.g.
`crux collect trees/lego_stack_collect.yaml --episodes 200 --workers 2 --seed 20000
--out data/lego_p06_fresh -p p=0.6`). Reads only; the policy files are not written.
Prints markdown rows for docs/learning.md: the shipped lambdas (as trees run them) and the
recipe of `crux train` re-picked on the calibration half, each without and with the veto
(its threshold calibrated on the calibration half: none when no threshold raises F_0.5),
then the shipped lambdas under vetoes forced at the 90th / 75th / 50th percentile of the
critics' std at the ticks where the rule fires on the calibration half: what vetoing costs.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from skills.learning.checkpoint import load_policy
from skills.learning.dataset import locate
from skills.learning.q_success import QSuccessCheck, calibrate_veto, calibration_split
from skills.learning.replay import load_transitions
from skills.learning.train import LAMBDAS, EpisodeQ, calibrated_thresholds, episode_q, q_scores


def _row(name: str, lam: dict[str, float], spread: float | None, cal: dict, rep: dict) -> str:
    lams = " / ".join(f"{lam[k]:.3f}" for k in LAMBDAS)
    veto = "off" if spread is None else f"std > {spread:g} R"

    def cell(s: dict) -> str:
        right = round(s["precision"] * s["fired"])
        return (f"{s['precision']:.3f} / {s['recall']:.3f} ({right} of {s['fired']} firings "
                f"right; {s['successes']} successes)")  # fmt: skip

    return f"| {name} | {lams} | {veto} | {cell(cal)} | {cell(rep)} |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policy", type=Path)
    ap.add_argument("dataset", type=locate, help="dataset folder, Minari id or earlier path")
    args = ap.parse_args()
    torch.set_num_threads(1)
    agent, info = load_policy(args.policy)
    c = agent.config
    data = load_transitions(args.dataset, c.image_px if c.use_image else None)
    episodes: list[EpisodeQ] = episode_q(agent, data)
    cal_ids, rep_ids = calibration_split([e.episode for e in episodes],
                                         [e.success for e in episodes])  # fmt: skip
    cal = [e for e in episodes if e.episode in set(cal_ids)]
    rep = [e for e in episodes if e.episode in set(rep_ids)]
    R = c.success_reward
    shipped = {k: float(info["q_success_calibrated"][k]) for k in LAMBDAS}
    veto = calibrate_veto([(e.q, e.spread, e.success) for e in cal], R, shipped)["max_spread"]
    recipe = calibrated_thresholds(episodes, c)
    lam = {k: recipe[k] for k in LAMBDAS}
    rv = recipe["ensemble_veto"]
    rows = [
        _row("shipped", shipped, None, q_scores(cal, R, shipped, None),
             q_scores(rep, R, shipped, None)),
        _row("shipped + veto", shipped, veto, q_scores(cal, R, shipped, veto),
             q_scores(rep, R, shipped, veto)),
        _row(f"re-picked (scale {recipe['scale']:g})", lam, None, recipe["calibration_split"],
             recipe["report_split"]),
        _row("re-picked + veto", lam, rv["max_spread"], rv["calibration_split"],
             rv["report_split"]),
    ]  # fmt: skip
    check = QSuccessCheck(R, **shipped)
    at_fire = [float(e.spread[t]) / R for e in cal if (t := check.first_fire(e.q)) is not None]
    for pct in (90, 75, 50):
        forced = round(float(np.percentile(at_fire, pct)), 4)
        fit, held = q_scores(cal, R, shipped, forced), q_scores(rep, R, shipped, forced)
        rows.append(_row(f"shipped, veto forced at p{pct}", shipped, forced, fit, held))
    print(f"policy {args.policy}, dataset {args.dataset}: {len(episodes)} episodes "
          f"({sum(e.success for e in episodes)} successes); calibration {len(cal)}, "
          f"report {len(rep)}")  # fmt: skip
    print("| thresholds | lambdas s / h / l | veto | calibration half: precision / recall "
          "| report half: precision / recall |")  # fmt: skip
    print("|---|---|---|---|---|")
    print("\n".join(rows))
    spreads = [float(v) for e in episodes for v in e.spread / R]
    spreads.sort()
    quart = [spreads[int(q * (len(spreads) - 1))] for q in (0.1, 0.5, 0.9, 0.99)]
    print("critics' std / R over all ticks, p10 / p50 / p90 / p99: "
          + " / ".join(f"{v:.4f}" for v in quart))  # fmt: skip
    print(json.dumps({"split": recipe["split"]}))


if __name__ == "__main__":
    main()
