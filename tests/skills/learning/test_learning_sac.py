"""The learner: stacked vs loop critics, the REDQ TD target, truncation vs termination, and a
1-D reach task whose optimal action is known (the trained actor must beat random)."""

from __future__ import annotations

import torch
from torch_threads import one_thread  # noqa: F401 (autouse fixture)

from skills.learning.agent import Agent
from skills.learning.config import TrainConfig
from skills.learning.networks import LoopCritics, StackedCritics
from skills.learning.replay import Transitions
from skills.learning.sac import Batch, make_optimisers, subset, td_target, train_step


def test_stacked_critics_compute_the_loop_ensemble() -> None:
    torch.manual_seed(0)
    stacked = StackedCritics(10, 26, 128)
    with torch.no_grad():  # non-trivial LayerNorm affine parameters
        for p in list(stacked.ln_weights) + list(stacked.ln_biases):
            p.add_(torch.randn_like(p) * 0.3)
    loop = LoopCritics(10, 26, 128)
    loop.copy_from(stacked)
    obs, act = torch.randn(64, 22), torch.randn(64, 4)
    q_stacked, q_loop = stacked(obs, act), loop(obs, act)
    assert q_stacked.shape == (10, 64)
    torch.testing.assert_close(q_stacked, q_loop, rtol=1e-5, atol=1e-5)
    idx = torch.tensor([7, 2])
    torch.testing.assert_close(stacked(obs, act, idx), q_loop[idx], rtol=1e-5, atol=1e-5)


def _constant_target_agent() -> Agent:
    """Target critic i outputs exactly i + 1 whatever the input; alpha 0: y is readable."""
    cfg = TrainConfig(use_image=False, alpha=0.0, gamma=0.5)
    agent = Agent(3, 2, cfg)
    with torch.no_grad():
        agent.target_critics.weights[2].zero_()
        agent.target_critics.biases[2].copy_(torch.arange(1.0, 11.0).view(10, 1, 1))
    return agent


def _batch(n: int, terminated: float) -> Batch:
    return Batch(
        torch.randn(n, 3), None, torch.zeros(n, 2), torch.full((n,), 2.0),
        torch.randn(n, 3), None, torch.full((n,), terminated),
    )  # fmt: skip


def test_td_target_is_the_min_of_two_distinct_target_critics() -> None:
    agent = _constant_target_agent()
    gen = torch.Generator().manual_seed(1)
    pairs = set()
    for _ in range(300):
        idx = subset(10, 2, gen)
        assert len(set(idx.tolist())) == 2  # without replacement
        pairs.add(tuple(sorted(idx.tolist())))
        y = td_target(agent, _batch(5, 0.0), idx)
        expected = 2.0 + 0.5 * (min(idx.tolist()) + 1)
        torch.testing.assert_close(y, torch.full((5,), expected))
    assert len(pairs) > 30  # a fresh subset each update, not a fixed pair


def test_truncation_bootstraps_and_success_terminates() -> None:
    agent = _constant_target_agent()
    idx = torch.tensor([4, 6])
    truncated = td_target(agent, _batch(4, 0.0), idx)  # truncation is not a termination
    torch.testing.assert_close(truncated, torch.full((4,), 2.0 + 0.5 * 5.0))
    success = td_target(agent, _batch(4, 1.0), idx)
    torch.testing.assert_close(success, torch.full((4,), 2.0))


def test_a_training_step_runs_only_two_target_critics_per_update() -> None:
    agent = Agent(3, 2, TrainConfig(use_image=False, batch_size=8))
    seen: list[int] = []
    forward = agent.target_critics.forward

    def spy(obs: torch.Tensor, act: torch.Tensor, idx: torch.Tensor | None = None) -> torch.Tensor:
        out = forward(obs, act, idx)
        seen.append(out.shape[0])
        return out

    agent.target_critics.forward = spy  # type: ignore[method-assign]
    before = [p.clone() for p in agent.target_parameters()]
    train_step(agent, make_optimisers(agent), [_batch(8, 0.0) for _ in range(6)])
    assert seen == [2] * 5  # utd = 5 critic updates, each evaluating 2 target critics
    moved = [not torch.equal(a, b) for a, b in zip(before, agent.target_parameters(), strict=True)]
    assert any(moved)  # Polyak moved the targets


def _reach_data(n: int, gen: torch.Generator) -> Transitions:
    """1-D reach: x' = clip(x + 0.25 a); reward 10 and termination within 0.1 of 0."""
    x = torch.rand(n, 1, generator=gen) * 2 - 1
    a = torch.rand(n, 1, generator=gen) * 2 - 1
    x2 = (x + 0.25 * a).clamp(-1, 1)
    done = (x2.abs() < 0.1).float().squeeze(1)
    zeros = torch.zeros(n, dtype=torch.long)
    return Transitions(
        x, x2, None, None, a, 10.0 * done, done, torch.zeros(n, dtype=torch.bool),
        zeros, zeros, torch.zeros(n, dtype=torch.bool), torch.zeros(n, 4),
    )  # fmt: skip


def _success_rate(act: object, starts: torch.Tensor) -> float:
    x = starts.clone()
    done = torch.zeros(len(x), dtype=torch.bool)
    for _ in range(8):
        x = torch.where(done[:, None], x, (x + 0.25 * act(x)).clamp(-1, 1))  # type: ignore[operator]
        done |= x.abs().squeeze(1) < 0.1
    return done.float().mean().item()


def test_offline_sac_learns_a_1d_reach_better_than_random() -> None:
    torch.manual_seed(0)
    gen = torch.Generator().manual_seed(0)
    cfg = TrainConfig(use_image=False, batch_size=128, gamma=0.9, polyak=0.98, hidden=32, utd=2)
    data = _reach_data(2000, gen)
    agent = Agent(1, 1, cfg)
    opt = make_optimisers(agent)
    for _ in range(300):
        train_step(agent, opt, [data.sample(cfg.batch_size, gen) for _ in range(cfg.utd + 1)], gen)
    starts = torch.linspace(-1, 1, 101)[:, None]
    with torch.no_grad():
        learned = _success_rate(lambda x: agent.actor(agent.features(x, None))[2], starts)
    random = _success_rate(lambda x: torch.rand(x.shape, generator=gen) * 2 - 1, starts)
    assert learned >= 0.9, learned  # the optimal policy (a = -sign x) reaches from anywhere in 4
    assert learned > random + 0.3, (learned, random)
