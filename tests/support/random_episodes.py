"""Random episodes of the learned insert's shapes (16-px wrist crops, the state keys, 4-D
actions) for the tests that need a dataset on disk without collecting one."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from skills.learning.dataset import Episode


def random_episode(
    rng: np.random.Generator, steps: int, success: bool, attrs: dict[str, Any] | None = None
) -> Episode:
    """`steps` random transitions ending in success (reward 10 on the last) or truncation;
    `attrs` beside `success` (e.g. what a collection records of its segment)."""
    obs: dict[str, NDArray[Any]] = {
        "wrist": rng.integers(0, 256, (steps + 1, 16, 16, 3), dtype=np.uint8),
        "ft": rng.normal(size=(steps + 1, 6)).astype(np.float32),
        "ctrl_error": rng.normal(scale=1e-3, size=(steps + 1, 6)).astype(np.float32),
        "ee_velocity": rng.normal(scale=1e-2, size=(steps + 1, 6)).astype(np.float32),
        "prev_action": rng.uniform(-1, 1, (steps + 1, 4)).astype(np.float32),
    }
    term = np.zeros(steps, bool)
    term[-1] = success
    return Episode(
        observations=obs,
        actions=rng.uniform(-1, 1, (steps, 4)).astype(np.float32),
        rewards=10.0 * term,
        terminations=term,
        truncations=~term & (np.arange(steps) == steps - 1),
        infos={"tcp_rel_goal": np.zeros((steps + 1, 4), np.float32)},
        attrs={"success": success, **(attrs or {})},
    )
