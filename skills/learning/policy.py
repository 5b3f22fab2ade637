"""A trained policy at deployment: act and Q(s, pi(s)) for one observation, fast.

Batch 1 on the CPU: one features pass shared by the actor and the stacked critic ensemble
(one batched matmul for all critics), under inference mode. Actions are deterministic
(tanh of the Gaussian mean), as in SAC evaluation.

torch is imported when a policy is loaded, not with this module: the leaves that name a
policy import it, and `crux validate` / `crux show` must not pay torch's seconds. The loaded
networks are shared per weights file and process (an evaluation worker runs hundreds of
trials of one policy; nothing here changes them).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from skills.learning.policy_files import paths, read_sidecar, sha256

if TYPE_CHECKING:
    from skills.learning.agent import Agent

_AGENTS: dict[tuple[str, str], tuple[Agent, dict[str, Any]]] = {}


def _shared_agent(stem: Path | str) -> tuple[Agent, dict[str, Any]]:
    """The agent of these weights (by content), loaded once per process; a copy of its
    sidecar. The sidecar and the weights' sha256 are checked at every call."""
    from skills.learning.checkpoint import load_policy

    weights, _ = paths(stem)
    info = read_sidecar(stem)
    key = (str(weights.resolve()), info.get("weights_sha256") or sha256(weights))
    if key not in _AGENTS:
        _AGENTS[key] = load_policy(stem)
    agent, loaded = _AGENTS[key]
    return agent, dict(loaded)


class Policy:
    """Loaded from `policies/NAME` (the .safetensors + .json pair)."""

    def __init__(self, stem: Path | str):
        import torch

        torch.set_num_threads(1)  # batch 1 gains nothing from threads; 2 shared cores thrash
        self.agent, self.info = _shared_agent(stem)
        self.config = self.agent.config

    @property
    def success_reward(self) -> float:
        return self.config.success_reward

    def act_q(self, obs: dict[str, NDArray]) -> tuple[NDArray[np.float32], float, float]:
        """(action in [-1, 1]^A, ensemble-mean Q(s, pi(s)), the critics' std of it: what the
        ensemble veto reads) for one observation dict with the collection's keys
        (`skills.explore`)."""
        import torch

        from skills.learning.agent import IMAGE_KEY, state_vector
        from skills.learning.encoder import to_input

        with torch.inference_mode():
            state = torch.from_numpy(state_vector(obs))[None]
            image = None
            if self.config.use_image:
                image = to_input(torch.from_numpy(np.ascontiguousarray(obs[IMAGE_KEY]))[None],
                                 self.config.image_px)  # fmt: skip
            x = self.agent.features(state, image)
            _, _, action = self.agent.actor(x)
            qs = self.agent.critics(x, action)
            spread = float(qs.std(correction=0))
            return action[0].numpy().astype(np.float32), float(qs.mean()), spread

    def describe(self) -> dict[str, Any]:
        """The sidecar's provenance fields (for traces and reports)."""
        keys = ("dataset", "dataset_sha256", "git_commit", "command", "steps")
        return {k: self.info.get(k) for k in keys}
