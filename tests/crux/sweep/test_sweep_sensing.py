"""The sensing axis of the sweeps: `TrainConfig.observations` picks the state keys the
networks read (camera only = no F/T), through training, saving and loading a policy."""

from __future__ import annotations

from pathlib import Path

import torch

from skills.learning.agent import Agent, state_columns
from skills.learning.checkpoint import load_policy, save_policy
from skills.learning.config import TrainConfig

STATE_DIM, ACT_DIM = 22, 4  # ft 6, ctrl_error 6, ee_velocity 6, prev_action 4
SMALL = {"n_critics": 2, "hidden": 16, "use_image": False}


def test_state_columns_follow_the_collection_layout() -> None:
    assert state_columns(("ft",), ACT_DIM) == list(range(0, 6))
    assert state_columns(("prev_action", "ee_velocity"), ACT_DIM) == list(range(12, 22))
    assert len(state_columns(("ft", "ctrl_error", "ee_velocity", "prev_action"), ACT_DIM)) == 22


def test_an_agent_without_ft_ignores_the_ft_columns(tmp_path: Path) -> None:
    torch.manual_seed(0)
    config = TrainConfig(observations=("ctrl_error", "ee_velocity", "prev_action"), **SMALL)
    agent = Agent(STATE_DIM, ACT_DIM, config).eval()
    assert agent.actor.trunk[0].in_features == 16  # 22 state columns minus the 6 of F/T
    state = torch.randn(8, STATE_DIM)
    other_ft = state.clone()
    other_ft[:, :6] += 5.0
    other_error = state.clone()
    other_error[:, 6:12] += 5.0
    with torch.no_grad():
        base = agent.actor(agent.features(state, None))[2]
        assert torch.equal(base, agent.actor(agent.features(other_ft, None))[2])
        assert not torch.allclose(base, agent.actor(agent.features(other_error, None))[2])
    save_policy(agent, tmp_path / "camera", {})
    loaded, info = load_policy(tmp_path / "camera")
    assert info["config"]["observations"] == ["ctrl_error", "ee_velocity", "prev_action"]
    with torch.no_grad():
        assert torch.equal(base, loaded.actor(loaded.features(other_ft, None))[2])


def test_the_default_reads_every_key_as_before() -> None:
    agent = Agent(STATE_DIM, ACT_DIM, TrainConfig(**SMALL))
    assert agent.columns is None
    assert agent.actor.trunk[0].in_features == STATE_DIM
