"""The critical-segment Gymnasium envs on the real simulated cell."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pydantic import ValidationError

import sim.envs
from sim.envs import InsertEnv, InsertEnvConfig, insert_command, move_target
from skills.robot import Pose


def _oracle(env: InsertEnv) -> np.ndarray:
    """Ground-truth policy: align x, y and yaw first, descend only when within 0.1 mm."""
    state = env.robot.state()
    d = env.goal_tcp.p - state.ee_pose.p
    scale = env.config.max_speed * env.robot.period
    a = np.zeros(4, np.float32)
    a[:2] = np.clip(d[:2] / scale, -1.0, 1.0)
    a[2] = -1.0 if np.linalg.norm(d[:2]) < 1e-4 else 1.0
    dyaw = env.scene.goal_yaw_nearest(env.goal_tcp, state.ee_pose.yaw) - state.ee_pose.yaw
    a[3] = np.clip(dyaw / (env.config.max_yaw_rate * env.robot.period), -1.0, 1.0)
    return a


@pytest.mark.parametrize("env_id", sorted(sim.envs.ENV_IDS))
def test_registered_env_passes_the_gymnasium_checker(env_id: str) -> None:
    env = gym.make(env_id)
    assert isinstance(env.unwrapped, InsertEnv)
    assert env.unwrapped.scene.name == sim.envs.ENV_IDS[env_id]
    check_env(env.unwrapped, skip_render_check=False)
    obs, _ = env.reset(seed=0)
    assert obs["wrist"].dtype == np.uint8 and obs["wrist"].shape == (224, 224, 3)
    assert {k: v.shape for k, v in obs.items() if k != "wrist"} == {
        "ft": (6,),
        "ctrl_error": (6,),
        "ee_velocity": (6,),
        "prev_action": (4,),
    }
    env.close()


# The TCP criterion (the paper's) fires for the brick once it sits on the studs within 1 mm of
# home: the planned push-down finishes it, so there the outcome may still be partial.
@pytest.mark.parametrize(
    ("env_id", "seed", "fully_in"),
    [("crux/PegInHole-Insert-v0", 0, True), ("crux/LegoStack-Insert-v0", 1, False)],
)
def test_oracle_policy_earns_the_sparse_reward_and_terminates(
    env_id: str, seed: int, fully_in: bool
) -> None:
    env = gym.make(env_id)
    u = env.unwrapped
    _, info = env.reset(seed=seed)
    assert not info["is_success"] and info["tcp_goal_distance"] > u.scene.insertion_depth
    rewards = []
    for _ in range(150):
        _, reward, terminated, truncated, info = env.step(_oracle(u))
        rewards.append(reward)
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert rewards[-1] == 10.0 and sum(rewards[:-1]) == 0.0
    assert info["tcp_goal_distance"] <= u.config.success_epsilon
    assert info["gt_success"] if fully_in else (info["gt_success"] or info["gt_partial"])
    assert info["gt_depth_residual"] < 1e-3
    env.close()


def test_zero_action_truncates_at_150_steps_without_reward() -> None:
    env = gym.make("crux/PegInHole-Insert-v0")
    env.reset(seed=4)
    total, steps = 0.0, 0
    while True:
        _, reward, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        total, steps = total + reward, steps + 1
        if terminated or truncated:
            break
    assert steps == 150 and truncated and not terminated and total == 0.0
    assert not info["gt_success"]
    env.close()


def test_ground_truth_reward_source_rewards_the_scene_outcome() -> None:
    env = InsertEnv("peg_in_hole", config={"reward_source": "ground_truth"})
    env.reset(seed=0)
    for _ in range(150):
        _, reward, terminated, _, info = env.step(_oracle(env))
        if terminated:
            break
        assert reward == 0.0 and not info["gt_success"]
    assert terminated and reward == 10.0 and info["gt_success"]
    env.close()


def test_insert_force_defaults_to_the_scene_and_can_be_overridden() -> None:
    for scene, config, expected in (
        ("lego_stack", {}, 15.0),
        ("peg_in_hole", {"insert_force": 6.0}, 6.0),
    ):
        env = InsertEnv(scene, config=config)
        assert env.insert_force == expected
        env.close()


def test_old_config_names_say_the_critical_segment_names() -> None:
    """The env's names are the task spec's (`skills.critical_segment`): an old one is refused
    with the name to write, not silently ignored or reported as merely unknown."""
    for old, new in (("press_force", "insert_force"), ("eps", "success_epsilon")):
        with pytest.raises(ValidationError, match=f"'{old}' is now {new}"):
            InsertEnvConfig.model_validate({old: 0.001})


def test_seeded_start_is_reproducible_and_offset_within_bounds() -> None:
    env = InsertEnv("peg_in_hole", config={"start_offset": 0.003})
    starts = []
    for seed in (7, 7, 8):
        env.reset(seed=seed)
        starts.append(env.robot.state().ee_pose.p - env.goal_tcp.p)
    np.testing.assert_allclose(starts[0], starts[1], atol=1e-9)
    assert np.linalg.norm(starts[0][:2] - starts[2][:2]) > 1e-4
    for d in starts:
        assert np.all(np.abs(d[:2]) < 0.003 + 5e-4)  # offset plus tracking error
        assert d[2] == pytest.approx(env.scene.insertion_depth + 0.004, abs=1e-3)
    env.close()


def test_actions_move_the_target_in_free_space_and_press_in_contact() -> None:
    cfg = InsertEnvConfig(max_speed=0.03, max_yaw_rate=0.3)
    start = Pose((0.5, 0.0, 0.1), (0.0, 1.0, 0.0, 0.0))
    a = np.array([1.0, -0.5, -1.0, 1.0])
    target = move_target(start, a, in_contact=False, config=cfg, period=0.1)
    np.testing.assert_allclose(target.p - start.p, [0.003, -0.0015, -0.003], atol=1e-12)
    assert target.yaw - start.yaw == pytest.approx(0.03, abs=1e-9)
    assert insert_command(target, a, in_contact=False, insert_force=12.0).force_axes == ()
    target = move_target(start, a, in_contact=True, config=cfg, period=0.1)
    assert target.p[2] == start.p[2]
    cmd = insert_command(target, a, in_contact=True, insert_force=12.0)
    assert cmd.force_axes == (2,) and cmd.wrench[2] == pytest.approx(-12.0)
    lift = np.array([0.0, 0.0, 1.0, 0.0])
    assert insert_command(target, lift, in_contact=True, insert_force=12.0).wrench[2] == 0.0
    clipped = move_target(start, np.array([0, 0, 5.0, 0]), in_contact=False, config=cfg, period=0.1)
    assert clipped.p[2] - start.p[2] == pytest.approx(0.003)  # actions are clipped to [-1, 1]
