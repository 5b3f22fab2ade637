"""The offline SAC update with the paper's RLPD-style changes, top to bottom.

One training step = `utd` critic updates (each on a fresh batch, each followed by a Polyak
update of the targets) + one actor update. TD target:
    y = r + gamma * (1 - terminated) * (min_{i in S} Q'_i(s', a') - alpha log pi(a'|s')),
    a' ~ pi(s'), S = `n_subset` distinct critics drawn afresh for every update.
Only success terminates; a truncated transition bootstraps like any other (the episode was
cut by the clock, not ended by the world). alpha is fixed.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from skills.learning.agent import Agent


@dataclass
class Batch:
    """Transitions (s, a, r, s', terminated); images are uint8 (B, 3, px, px) or None."""

    state: Tensor
    image: Tensor | None
    action: Tensor
    reward: Tensor
    next_state: Tensor
    next_image: Tensor | None
    terminated: Tensor  # 1.0 for success, 0.0 otherwise (truncation included)


@dataclass
class Optimisers:
    critic: torch.optim.Adam
    actor: torch.optim.Adam


def make_optimisers(agent: Agent) -> Optimisers:
    c = agent.config
    return Optimisers(
        critic=torch.optim.Adam(agent.online_critic_parameters(), lr=c.critic_lr),
        actor=torch.optim.Adam(agent.actor.parameters(), lr=c.actor_lr),
    )


def subset(n: int, k: int, generator: torch.Generator | None = None) -> Tensor:
    """k distinct critic indices out of n (REDQ/RLPD: without replacement)."""
    return torch.randperm(n, generator=generator)[:k]


@torch.no_grad()
def td_target(agent: Agent, batch: Batch, idx: Tensor) -> Tensor:
    """y for the batch, from the target critics `idx` only."""
    c = agent.config
    x_next = agent.features(batch.next_state, batch.next_image, augment=True)
    a_next, logp_next, _ = agent.actor(x_next)
    x_next_t = agent.features(batch.next_state, batch.next_image, target=True, augment=True)
    q_next = agent.target_critics(x_next_t, a_next, idx).min(0).values - c.alpha * logp_next
    return batch.reward + c.gamma * (1.0 - batch.terminated) * q_next


def critic_update(agent: Agent, opt: Optimisers, batch: Batch, idx: Tensor) -> dict[str, float]:
    y = td_target(agent, batch, idx)
    x = agent.features(batch.state, batch.image, augment=True)
    q = agent.critics(x, batch.action)  # (N, B)
    loss = (q - y).pow(2).mean(1).sum()  # each critic regresses y; summed over the ensemble
    opt.critic.zero_grad(set_to_none=True)
    loss.backward()
    opt.critic.step()
    agent.polyak_update()
    return {"critic_loss": loss.item() / agent.config.n_critics, "q_mean": q.mean().item()}


def actor_update(agent: Agent, opt: Optimisers, batch: Batch) -> dict[str, float]:
    """Maximise the ensemble-mean Q minus alpha log pi; the encoder is not trained here."""
    c = agent.config
    with torch.no_grad():
        x = agent.features(batch.state, batch.image, augment=True)
    a, logp, _ = agent.actor(x)
    q = agent.critics(x, a).mean(0)
    loss = (c.alpha * logp - q).mean()
    opt.actor.zero_grad(set_to_none=True)
    loss.backward()
    opt.actor.step()
    return {"actor_loss": loss.item(), "entropy": -logp.mean().item()}


def train_step(
    agent: Agent, opt: Optimisers, batches: list[Batch], generator: torch.Generator | None = None
) -> dict[str, float]:
    """`utd` critic updates (one per batch but the last) + one actor update on the last."""
    c = agent.config
    assert len(batches) == c.utd + 1, f"need {c.utd + 1} batches, got {len(batches)}"
    metrics: dict[str, float] = {}
    for batch in batches[:-1]:
        metrics = critic_update(agent, opt, batch, subset(c.n_critics, c.n_subset, generator))
    # critic gradients from the actor loss are dropped: opt.critic zeroes them before use
    return {**metrics, **actor_update(agent, opt, batches[-1])}
