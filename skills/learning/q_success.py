"""The success check from the Q-function (no py_trees here; `behaviours.learned` ticks it).

success if Q(s, pi(s)) > lambda_success * R, or the hysteresis H(t): Q exceeded
lambda_high * R earlier and is now below lambda_low * R (Q drops sharply once the insertion
point is passed, because the critics never saw what follows a success).

The ensemble veto (optional, `max_spread`) refuses a firing while the critics disagree: the
spread is the standard deviation of the N critics' Q(s, pi(s)) at that tick, in units of R.
Std rather than max - min: the range of N critics is set by the two most extreme ones and
grows with N even at a fixed disagreement, the std uses all ten and is what the ensemble's
mean is uncertain by.

Calibration picks the lambdas' scale and the veto's threshold on one half of the held-out
episodes (`calibration_split`) and reports precision / recall on the other, so the reported
numbers are not the ones the choice was fitted to.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass
class QSuccessCheck:
    """Stateful over one insert attempt; `reset()` before the next."""

    reward: float
    lambda_success: float = 0.93
    lambda_high: float = 0.8
    lambda_low: float = 0.6
    max_spread: float | None = None  # the ensemble veto, in units of R (None: no veto)
    exceeded_high: bool = field(default=False, init=False)  # state, not a setting

    def reset(self) -> None:
        self.exceeded_high = False

    def update(self, q: float, spread: float = 0.0) -> bool:
        """Feed this tick's Q (and the critics' std); True when the rule says the insert has
        succeeded and the veto (if any) lets it: a NaN spread vetoes."""
        return self._rule(q) and (
            self.max_spread is None or spread <= self.max_spread * self.reward
        )

    def _rule(self, q: float) -> bool:
        if q > self.lambda_success * self.reward:
            return True
        if self.exceeded_high and q < self.lambda_low * self.reward:
            return True
        self.exceeded_high = self.exceeded_high or q > self.lambda_high * self.reward
        return False

    def first_fire(self, qs: NDArray, spreads: NDArray | None = None) -> int | None:
        """The first index of a Q sequence (and the critics' std beside it) at which the check
        fires (None: never)."""
        self.reset()
        q_arr = np.asarray(qs, float)
        s_arr = np.zeros_like(q_arr) if spreads is None else np.asarray(spreads, float)
        for t, (q, spread) in enumerate(zip(q_arr, s_arr, strict=True)):
            if self.update(float(q), float(spread)):
                return t
        return None


def precision_recall(fired: list[bool], success: list[bool]) -> dict[str, float]:
    """Episode-level: precision P(success | fired), recall P(fired | success)."""
    f, s = np.asarray(fired, bool), np.asarray(success, bool)
    tp = int((f & s).sum())
    return {
        "precision": tp / max(int(f.sum()), 1),
        "recall": tp / max(int(s.sum()), 1),
        "episodes": int(len(f)),
        "successes": int(s.sum()),
        "fired": int(f.sum()),
    }


def f_half(scores: dict[str, float]) -> float:
    """F_0.5 of a precision / recall pair: precision counts double (a false success skips the
    rest of the insert)."""
    p_, r_ = scores["precision"], scores["recall"]
    return 1.25 * p_ * r_ / max(0.25 * p_ + r_, 1e-12)


def calibration_split(ids: list[int], success: list[bool]) -> tuple[list[int], list[int]]:
    """(calibration, report) episode ids of the held-out episodes: those of each outcome in
    id order go alternately to each half, so both halves see successes and failures and the
    split is a function of the ids alone (recorded in the sidecar)."""
    halves: tuple[list[int], list[int]] = ([], [])
    for outcome in (True, False):
        chosen = sorted(int(i) for i, ok in zip(ids, success, strict=True) if ok is outcome)
        for k, i in enumerate(chosen):
            halves[k % 2].append(i)
    return sorted(halves[0]), sorted(halves[1])


def calibrate_veto(
    episodes: list[tuple[NDArray, NDArray, bool]], reward: float, lambdas: dict[str, float]
) -> dict[str, Any]:
    """The ensemble veto's threshold for these lambdas, from episodes ((Q sequence, critics'
    std sequence, success) each): the `max_spread` in {0.0025 R, 0.005 R, ..., 0.5 R, none}
    that maximises F_0.5; ties go to the laxest (none, when vetoing gains nothing)."""
    success = [ok for _, _, ok in episodes]
    best: tuple[float, dict[str, Any]] | None = None
    for max_spread in [None, *np.round(np.arange(0.5, 0.0, -0.0025), 4)]:  # laxest first
        check = QSuccessCheck(reward, **lambdas, max_spread=max_spread)
        fired = [check.first_fire(q, sp) is not None for q, sp, _ in episodes]
        pr = precision_recall(fired, success)
        if best is None or f_half(pr) > best[0]:  # strictly better: ties keep the laxer
            value = None if max_spread is None else float(max_spread)
            best = (f_half(pr), {"max_spread": value, **pr})
    assert best is not None
    return best[1]


def calibrate(
    episodes: list[tuple[NDArray, bool]], reward: float, base: tuple[float, float, float]
) -> dict[str, float]:
    """The thresholds for these critics, from held-out episodes ((Q sequence, success) each).

    Offline critics are off in scale (overestimating, or short of R after too few updates),
    so the paper's lambdas are scaled together by the factor in [0.2, 1.5] that maximises
    F_0.5 (precision counts double: a false success skips the rest of the insert); ties go
    to the factor nearest 1. Returns the lambdas and the precision / recall they reach."""
    success = [ok for _, ok in episodes]
    best: tuple[float, float, dict[str, float]] | None = None
    for scale in np.round(np.arange(0.2, 1.5001, 0.01), 2):
        lam = [float(scale * b) for b in base]
        check = QSuccessCheck(reward, *lam)
        fired = [check.first_fire(q) is not None for q, _ in episodes]
        pr = precision_recall(fired, success)
        key = (f_half(pr), -abs(scale - 1.0))
        if best is None or key > best[:2]:
            names = ("lambda_success", "lambda_high", "lambda_low")
            best = (*key, {"scale": float(scale), **dict(zip(names, lam, strict=True)), **pr})
    assert best is not None
    return best[2]
