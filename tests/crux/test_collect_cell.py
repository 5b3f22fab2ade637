"""`crux collect --cell`: episodes through the FR3 backend's loop with the stand-in as the plant
(cells/fr3_standin.yaml) make a dataset that loads like the simulated cell's, its metadata
naming the cell; a robot's cell needs the objects' fixture poses, which a stand-in refuses;
the operator's prompt ends on Enter or Ctrl-C."""

from __future__ import annotations

import os
import signal
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from project import ROOT

from crux.cell_file import CellUnfit, load_cell
from crux.collect import CollectSpec, EpisodeRunner, collect, wait_for_enter
from crux.problems import Problems
from skills.learning.dataset import load, read_metadata

TREE = str(ROOT / "trees/lego_stack_collect.yaml")
SHORT = {"max_steps": 10}  # 10 exploration ticks: the replay and the format, in seconds
FIXTURE = """fixture:
  brick: {position: [0.47, -0.13, 0.0]}
  base_brick: {position: [0.5, 0.08, 0.0032]}
"""


def test_a_standin_collection_loads_like_a_simulated_one(tmp_path: Path) -> None:
    cell = str(ROOT / "cells/fr3_standin.yaml")
    runs = {}
    for name, where in (("sim", None), ("standin", cell)):
        spec = CollectSpec(TREE, "lego_stack", SHORT, cell=where)
        done = collect(spec, tmp_path / name, 2)
        assert (done.episodes, done.aborted) == (2, 0), done.last_reason
        runs[name] = (read_metadata(tmp_path / name / "data"), load(tmp_path / name))
    (sim_meta, sim), (cell_meta, standin) = runs["sim"], runs["standin"]
    assert sim_meta["cell"] is None and cell_meta["cell"] == cell
    assert set(cell_meta) == set(sim_meta)
    varies = ("dataset_id", "cell", "collection_time_s", "dataset_size")
    for key in set(sim_meta).difference(varies):  # spaces, env spec, tree, task, params, counts
        assert cell_meta[key] == sim_meta[key], key
    assert standin.total_episodes == 2 and standin.total_steps == 20
    with pytest.raises(FileExistsError, match="was collected on the simulated cell: resume it"):
        collect(CollectSpec(TREE, "lego_stack", SHORT, cell=cell), tmp_path / "sim", 3, resume=True)
    for a, b in zip(sim.iterate_episodes(), standin.iterate_episodes(), strict=True):
        for key, obs in a.observations.items():
            assert b.observations[key].shape == obs.shape
            assert b.observations[key].dtype == obs.dtype
        assert b.actions.shape == a.actions.shape
        assert set(b.infos) == set(a.infos)
        # the arm came to the part through the 1 kHz loop: it touched, then explored near it
        assert np.all(np.linalg.norm(b.infos["tcp_rel_safe"], axis=1) < 0.03)


def test_a_robot_cell_needs_the_objects_fixture_poses_and_a_wrist_camera(tmp_path: Path) -> None:
    spec = CollectSpec(TREE, "lego_stack", cell=str(ROOT / "cells/franka_sim.yaml"))
    with pytest.raises(CellUnfit, match="'fixture' has no pose for brick, base_brick"):
        EpisodeRunner(spec)  # refused before anything connects
    placed = tmp_path / "placed.yaml"
    placed.write_text((ROOT / "cells/franka_sim.yaml").read_text() + FIXTURE)
    with pytest.raises(CellUnfit, match="records the wrist camera's crop, and the cell has no"):
        EpisodeRunner(CollectSpec(TREE, "lego_stack", cell=str(placed)))


def test_the_standin_refuses_fixture_poses(tmp_path: Path) -> None:
    text = (ROOT / "cells/fr3_standin.yaml").read_text()
    path = tmp_path / "cell.yaml"
    path.write_text(text + FIXTURE)
    problems = Problems()
    assert load_cell(path, problems) is None
    (problem,) = problems
    assert problem.line == text.count("\n") + 1
    assert "'fixture': the stand-in's objects are where its scene puts them" in problem.message


@pytest.mark.parametrize("answer", ["enter", "ctrl-c"])
def test_the_operators_prompt_ends_on_enter_or_ctrl_c(
    answer: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The reset's prompt on a robot: Enter goes on, Ctrl-C stops the collection, even with
    the FR3 backend's SIGINT handler (which only stops the arm) in place; it stays in place."""
    read, write = os.pipe()
    monkeypatch.setattr(sys, "stdin", os.fdopen(read))
    swallowed: list[int] = []
    backend = signal.signal(signal.SIGINT, lambda signum, frame: swallowed.append(signum))
    act = (
        (lambda: os.write(write, b"\n"))
        if answer == "enter"
        else (lambda: os.kill(os.getpid(), signal.SIGINT))
    )
    timer = threading.Timer(0.2, act)
    timer.start()
    try:
        assert wait_for_enter("put the parts back, then press Enter") is (answer == "enter")
        assert swallowed == [] and capsys.readouterr().err == (
            "put the parts back, then press Enter\n"
        )
        os.kill(os.getpid(), signal.SIGINT)  # the backend's handler is back
        assert swallowed == [signal.SIGINT]
    finally:
        timer.join()
        signal.signal(signal.SIGINT, backend)
        os.close(write)
