"""`crux collect` runs the cell under the task's safety envelope, the one `crux run` and
`crux eval` build: a collection command over a limit ends the episode with a safety stop,
nothing is recorded, the robot holds, and the next episode's `reset_scene` re-arms it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from project import ROOT

from crux.collect import CollectSpec, EpisodeRunner
from skills.safety import envelope_of

TASK = str(ROOT / "tasks" / "peg_in_hole" / "task.yaml")  # safety.max_force: 60 N
TREE = """\
tree: press_collect
root:
  sequence:
    name: episode
    children:
      - reset_scene: {name: reset}
      - push_down: {name: press, force: 65.0, duration: 1.0}
"""


def test_a_collection_press_over_the_force_limit_stops_the_episode(tmp_path: Path) -> None:
    tree = tmp_path / "press_collect.yaml"
    tree.write_text(TREE)
    runner = EpisodeRunner(CollectSpec(str(tree), TASK, max_ticks=30))
    try:
        envelope = envelope_of(runner.robot)
        assert envelope is not None and envelope.limits.max_force == 60.0  # the task's
        first = runner.run(0)
        assert first.episode is None
        assert first.reason.startswith("safety: safety stop at t=")
        assert "command_force: commanded 65 N > 60 N" in first.reason
        stop = envelope.stop
        assert stop is not None and stop.limit == "command_force"
        held = runner.sim.state().ee_pose.p.copy()
        for _ in range(15):  # one second: the stopped cell holds its pose
            runner.robot.step()
        assert np.linalg.norm(runner.sim.state().ee_pose.p - held) < 1e-3
        second = runner.run(1)  # reset_scene re-armed the envelope, the press tripped it anew
        assert second.episode is None and "command_force" in second.reason
        assert envelope.stop is not None and envelope.stop is not stop
    finally:
        runner.close()
