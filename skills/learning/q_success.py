"""The success check from the Q-function (no py_trees here; `behaviours.learned` ticks it).

success if Q(s, pi(s)) > lambda_success * R, or the hysteresis H(t): Q exceeded
lambda_high * R earlier and is now below lambda_low * R (Q drops sharply once the insertion
point is passed, because the critics never saw what follows a success).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass
class QSuccessCheck:
    """Stateful over one insert attempt; `reset()` before the next."""

    reward: float
    lambda_success: float = 0.93
    lambda_high: float = 0.8
    lambda_low: float = 0.6
    exceeded_high: bool = False

    def reset(self) -> None:
        self.exceeded_high = False

    def update(self, q: float) -> bool:
        """Feed this tick's Q; True when the rule says the insert has succeeded."""
        if q > self.lambda_success * self.reward:
            return True
        if self.exceeded_high and q < self.lambda_low * self.reward:
            return True
        self.exceeded_high = self.exceeded_high or q > self.lambda_high * self.reward
        return False

    def first_fire(self, qs: NDArray) -> int | None:
        """The first index of a Q sequence at which the check fires (None: never)."""
        self.reset()
        for t, q in enumerate(np.asarray(qs, float)):
            if self.update(float(q)):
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
        p_, r_ = pr["precision"], pr["recall"]
        f = 1.25 * p_ * r_ / max(0.25 * p_ + r_, 1e-12)
        key = (f, -abs(scale - 1.0))
        if best is None or key > best[:2]:
            names = ("lambda_success", "lambda_high", "lambda_low")
            best = (*key, {"scale": float(scale), **dict(zip(names, lam, strict=True)), **pr})
    assert best is not None
    return best[2]
