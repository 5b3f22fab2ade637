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
