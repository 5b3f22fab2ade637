"""pi_explore in the simulated Lego cell through the real collection tree: greedy (p = 0)
episodes are short and mostly succeed, random (p = 1) ones run to the truncation, and every
recorded step stays inside the safe sphere plus the stated tracking tolerance."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import yaml

from crux.collect import CollectSpec, EpisodeRunner
from skills.learning.dataset import Episode

TREE = "trees/lego_stack_collect.yaml"
R_SAFE = 0.02  # tasks/lego_stack/task.yaml critical_segment.safe_sphere.radius
EPS = 0.0005  # its success_epsilon
# The filter acts once the TCP is outside the sphere; the impedance target is clamped 1 mm
# outside it (ExploreConfig.target_margin) and the TCP lags the target by the controller's
# tracking error, a fraction of a millimetre at these speeds: 2 mm is the stated allowance.
TOLERANCE = 0.002


def episodes(p: float, seeds: range, max_steps: int = 150) -> Iterator[Episode]:
    runner = EpisodeRunner(CollectSpec(TREE, "lego_stack", {"p": p, "max_steps": max_steps}))
    try:
        for seed in seeds:
            result = runner.run(seed)
            assert result.episode is not None, result.reason  # the replay itself must work
            yield result.episode
    finally:
        runner.close()


def check_layout(ep: Episode) -> None:
    t = ep.steps
    assert all(len(v) == t + 1 for v in ep.observations.values())
    assert all(len(v) == t + 1 for v in ep.infos.values())
    assert ep.actions.shape == (t, 4) and np.all(np.abs(ep.actions) <= 1.0)
    assert ep.observations["wrist"].dtype == np.uint8 and ep.observations["wrist"].std() > 5
    np.testing.assert_array_equal(ep.observations["prev_action"][1:], ep.actions)
    assert ep.terminations[:-1].sum() == 0 and ep.truncations[:-1].sum() == 0
    assert ep.terminations[-1] != ep.truncations[-1]  # exactly one way to end


@pytest.fixture(scope="module")
def greedy() -> list[Episode]:
    return list(episodes(0.0, range(4)))


@pytest.fixture(scope="module")
def random() -> list[Episode]:
    return list(episodes(1.0, range(100, 103)))


def test_greedy_episodes_are_short_and_reach_the_goal(greedy: list[Episode]) -> None:
    for ep in greedy:
        check_layout(ep)
    done = [ep for ep in greedy if ep.success]
    assert len(done) >= 3, [ep.steps for ep in greedy]
    for ep in done:
        assert ep.steps <= 40  # ~6 mm at 1 cm/s, then the press: well under the 150 limit
        assert ep.rewards[-1] == 10.0 and ep.rewards[:-1].sum() == 0.0
        final = ep.infos["tcp_rel_goal"][-1, :3]
        assert np.linalg.norm(final) <= EPS + 1e-6
        assert ep.infos["in_contact"][-1]  # the brick was pressed on, not hovering
    assert not any(ep.infos["safety_active"].any() for ep in greedy)


def test_random_episodes_run_to_the_truncation(random: list[Episode]) -> None:
    for ep in random:
        check_layout(ep)
    assert all(ep.steps == 150 and ep.truncations[-1] for ep in random)
    assert all(ep.rewards.sum() == 0.0 for ep in random)
    moves = np.concatenate([ep.actions for ep in random])
    assert np.abs(moves.mean(axis=0)).max() < 0.1 and moves.std(axis=0).min() > 0.5  # U(-1, 1)


def test_every_recorded_step_stays_in_the_safe_sphere(
    greedy: list[Episode], random: list[Episode]
) -> None:
    dist = np.concatenate(
        [np.linalg.norm(ep.infos["tcp_rel_safe"], axis=1) for ep in greedy + random]
    )
    assert dist.max() <= R_SAFE + TOLERANCE
    # and random exploration does reach the boundary, where the filter pulls it back
    assert dist.max() > 0.6 * R_SAFE
    assert any(ep.infos["safety_active"].any() for ep in random)


def test_ds_grasp_is_drawn_in_range_and_recorded(greedy: list[Episode]) -> None:
    ds = np.array([ep.attrs["ds_grasp"] for ep in greedy])
    bounds = np.array([0.002, 0.0, 0.0])  # trees/lego_stack_collect.yaml draw_grasp_offset
    assert np.all(np.abs(ds) <= bounds) and len({tuple(d) for d in ds}) == len(ds)
    for ep, d in zip(greedy, ds, strict=True):
        np.testing.assert_allclose(ep.infos["ds_grasp"], np.tile(d, (ep.steps + 1, 1)), atol=1e-6)
        # what an action meant (tasks/lego_stack/task.yaml), for the policy's sidecar
        assert ep.attrs["action_period"] == 1.0 / 15.0
        assert (ep.attrs["action_translation"], ep.attrs["action_rotation"]) == (0.002, 0.02)
        assert ep.attrs["action_insert_force"] == 10.0


def test_the_estimate_is_perturbed_but_the_goal_stays_the_fixture_truth(
    greedy: list[Episode],
) -> None:
    # tcp_rel_goal - tcp_rel_safe = sphere centre - goal: the sphere is placed from the
    # perturbed estimate, the goal from the fixture. Both sit on the target's z axis, so with
    # an exact estimate their xy difference is 0 and here it is the drawn error (<= 8 mm,
    # trees/lego_stack_collect.yaml estimate_error), the same on every step of an episode.
    shifts = []
    for ep in greedy:
        d = ep.infos["tcp_rel_goal"][:, :3] - ep.infos["tcp_rel_safe"]
        assert np.ptp(d, axis=0).max() < 1e-6
        shifts.append(float(np.linalg.norm(d[0, :2])))
    assert max(shifts) <= 0.008 + 5e-4 and len({round(s, 6) for s in shifts}) == len(shifts)
    assert sum(s > 1e-3 for s in shifts) >= 2, shifts
    # and greedy exploration still seats the brick: the goal it reached is the true one (the
    # studs would not let it reach a seated pose a few mm beside the true one)


def test_the_peg_tree_collects_too() -> None:
    runner = EpisodeRunner(CollectSpec("trees/peg_insert_collect.yaml", "peg_in_hole", {"p": 0.0}))
    try:
        results = [runner.run(seed) for seed in range(3)]
    finally:
        runner.close()
    # Collection runs under the task's envelope: seed 1's peg jams at 71 N, over the peg
    # task's 60 N, and the envelope ends that run (nothing recorded); the others seat.
    stopped = [r.reason for r in results if r.episode is None]
    assert [r.seed for r in results if r.episode is None] == [1], stopped
    assert stopped[0].startswith("safety: safety stop at") and "force" in stopped[0]
    for ep in (r.episode for r in results if r.episode is not None):
        check_layout(ep)
        assert ep.success and ep.steps <= 60  # 29 mm down at 1 cm/s, then seated
        assert np.linalg.norm(ep.infos["tcp_rel_goal"][-1, :3]) <= 0.001  # peg epsilon


def test_a_sphere_that_excludes_the_goal_records_nothing_and_says_why(tmp_path: Path) -> None:
    tree = yaml.safe_load(Path(TREE).read_text())
    explore = tree["root"]["sequence"]["children"][-1]["record"]["child"]["explore_insert"]
    segment = yaml.safe_load(Path("tasks/lego_stack/task.yaml").read_text())["critical_segment"]
    segment["safe_sphere"] = {"centre": [0.0, 0.0, 0.04], "radius": 0.01}  # goal ~30 mm below
    explore["segment"] = segment
    path = tmp_path / "bad_sphere.yaml"
    path.write_text(yaml.safe_dump(tree))
    runner = EpisodeRunner(CollectSpec(str(path), "lego_stack"))
    try:
        result = runner.run(0)
    finally:
        runner.close()
    assert result.episode is None
    assert "explore" in result.reason and "outside its 10.0 mm radius" in result.reason
