"""A trained policy at deployment: act and Q(s, pi(s)) for one observation, fast.

Batch 1 on the CPU: one features pass shared by the actor and the stacked critic ensemble
(one batched matmul for all critics), under inference mode. Actions are deterministic
(tanh of the Gaussian mean), as in SAC evaluation.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from skills.learning.agent import IMAGE_KEY, state_vector
from skills.learning.checkpoint import load_policy
from skills.learning.encoder import to_input


class Policy:
    """Loaded from `policies/NAME` (the .safetensors + .json pair)."""

    def __init__(self, stem: Path | str):
        torch.set_num_threads(1)  # batch 1 gains nothing from threads; 2 shared cores thrash
        self.agent, self.info = load_policy(stem)
        self.config = self.agent.config

    @property
    def success_reward(self) -> float:
        return self.config.success_reward

    @torch.inference_mode()
    def act_q(self, obs: dict[str, NDArray]) -> tuple[NDArray[np.float32], float]:
        """(action in [-1, 1]^A, ensemble-mean Q(s, pi(s))) for one observation dict with the
        collection's keys (`skills.explore`)."""
        state = torch.from_numpy(state_vector(obs))[None]
        image = None
        if self.config.use_image:
            image = to_input(torch.from_numpy(np.ascontiguousarray(obs[IMAGE_KEY]))[None],
                             self.config.image_px)  # fmt: skip
        x = self.agent.features(state, image)
        _, _, action = self.agent.actor(x)
        q = self.agent.critics(x, action).mean()
        return action[0].numpy().astype(np.float32), float(q)

    def describe(self) -> dict[str, Any]:
        """The sidecar's provenance fields (for traces and reports)."""
        keys = ("dataset", "dataset_sha256", "git_commit", "command", "steps")
        return {k: self.info.get(k) for k in keys}
