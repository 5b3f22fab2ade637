"""Sweep specs, plans and reports, without running a stage: located validation errors, the
grid's cells and shared stage jobs, the shipped specs' sizes, `crux sweep --dry-run`, and the
report from done records as the stages write them (rollouts for 90 %, which plots exist).

Expected positions come from the YAML text (`at`), never from the validator's output."""

from __future__ import annotations

import json
import textwrap
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from crux.cli import app
from crux.problems import Problem, TreeInvalid
from crux.sweep.grid import Plan, plan
from crux.sweep.report import groups, rollouts_needed, rows, write
from crux.sweep.run import locked
from crux.sweep.runners import JobOutcome
from crux.sweep.spec import load_sweep

GOOD = textwrap.dedent(
    """\
    sweep: t
    task: lego_stack
    collect: {tree: trees/lego_stack_collect.yaml, episodes: 5}
    train: {steps: 10}
    eval: {tree: trees/lego_stack.yaml, trials: 2}
    grid:
      noise_mm: [2, 6]
      seed: [0, 1]
    """
)


def at(text: str, needle: str) -> tuple[int, int]:
    index = text.index(needle)
    return text.count("\n", 0, index) + 1, index - (text.rfind("\n", 0, index) + 1) + 1


def problems(tmp_path: Path, text: str) -> list[Problem]:
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(TreeInvalid) as err:
        load_sweep(path)
    return err.value.problems


def test_structural_errors_are_located_with_suggestions(tmp_path: Path) -> None:
    text = GOOD.replace("  seed: [0, 1]", "  seeds: [0, 1]\n  sensing: [ft, lidar]")
    text = text.replace("trials: 2", "trials: 0")
    found = {(p.line, p.col): p for p in problems(tmp_path, text)}
    unknown = found[at(text, "seeds")]
    assert unknown.message == "unknown key 'grid.seeds'" and "did you mean 'seed'" in unknown.hint
    assert "lidar" in found[at(text, "lidar")].message
    assert "greater than 0" in found[at(text, "trials")].message
    assert len(found) == 3
    assert all(p.file.endswith("s.yaml") for p in found.values())


def test_what_the_stages_would_refuse_is_found_before_any_job(tmp_path: Path) -> None:
    text = GOOD.replace("trees/lego_stack.yaml", "trees/no_such_tree.yaml")
    text = text.replace("train: {steps: 10}", "train: {steps: 10, config: {batchsize: 8}}")
    text = text.replace("episodes: 5}", "episodes: 5, params: {q: 1}, noise_param: estimate_error}")
    text = text.replace("noise_mm: [2, 6]", "noise_mm: [2, 20]")  # the tree allows 15 mm at most
    found = problems(tmp_path, text)
    messages = "\n".join(str(p) for p in found)
    assert f"s.yaml:{at(text, 'tree: trees/no')[0]}:" in messages and "no tree file" in messages
    assert f"s.yaml:{at(text, 'batchsize')[0]}:" in messages and "Extra inputs" in messages
    assert "lego_stack_collect.yaml" in messages and "'q'" in messages  # the tree's own check
    assert "0.015" in messages  # 20 mm of estimate error, refused by the collection tree


def test_tags_never_construct_anything(tmp_path: Path) -> None:
    text = GOOD.replace("sweep: t", "sweep: !!python/object/apply:os.system [echo hi]")
    found = problems(tmp_path, text)
    assert any("not allowed" in p.message and (p.line, p.col) == (1, 8) for p in found)


def test_cells_share_the_stages_their_inputs_share(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text(GOOD)
    spec = load_sweep(tmp_path / "s.yaml")
    p = plan(spec, tmp_path / "out")
    names = ["seed=0 noise_mm=2", "seed=0 noise_mm=6", "seed=1 noise_mm=2", "seed=1 noise_mm=6"]
    assert [c.name for c in p.cells] == names  # axes in a fixed order, whatever the file's
    kinds = [j.kind for j in p.jobs.values()]
    # noise only changes the evaluation: one dataset and one policy per seed
    assert (kinds.count("collect"), kinds.count("train"), kinds.count("eval")) == (2, 2, 4)
    a, b = p.cells[0], p.cells[1]
    assert a.jobs["train"] == b.jobs["train"] and a.jobs["eval"] != b.jobs["eval"]
    noise = p.jobs[b.jobs["eval"]].inputs["overrides"]["perception"]
    assert noise == {
        "adapter": "oracle",
        "noise": {"distribution": "gaussian", "trans_mm": 6, "rot_deg": 6},
    }
    (tmp_path / "planar.yaml").write_text(GOOD.replace("eval: {", "eval: {noise_axes: planar, "))
    planar = plan(load_sweep(tmp_path / "planar.yaml"), tmp_path / "out")
    assert planar.jobs[planar.cells[1].jobs["eval"]].inputs["overrides"]["perception"]["noise"][
        "axes"] == "planar"  # fmt: skip
    assert planar.cells[1].jobs["train"] == b.jobs["train"]  # only the evaluation differs
    seeds = {p.jobs[c.jobs["collect"]].inputs["first_seed"] for c in p.cells}
    assert seeds == {0, 1_000_000}  # disjoint episode seeds per seed
    assert {p.jobs[c.jobs["eval"]].inputs["seed"] for c in p.cells} == {0}  # paired trials
    again = plan(load_sweep(tmp_path / "s.yaml"), tmp_path / "elsewhere")
    assert list(again.jobs) == list(p.jobs)  # keys do not depend on the folder
    told = GOOD.replace("episodes: 5}", "episodes: 5, noise_param: estimate_error}")
    (tmp_path / "s.yaml").write_text(told)
    per_noise = plan(load_sweep(tmp_path / "s.yaml"), tmp_path / "out")
    kinds = [j.kind for j in per_noise.jobs.values()]
    assert (kinds.count("collect"), kinds.count("train"), kinds.count("eval")) == (4, 4, 4)
    collect = per_noise.jobs[per_noise.cells[1].jobs["collect"]]
    assert collect.inputs["params"] == {"p": 0.8, "estimate_error": 0.006}  # 6 mm, in m
    changed = GOOD.replace("episodes: 5", "episodes: 6")
    (tmp_path / "s.yaml").write_text(changed)
    moved = plan(load_sweep(tmp_path / "s.yaml"), tmp_path / "out")
    assert not set(moved.jobs) & set(p.jobs)  # a new dataset: new policies and evaluations


def test_datasets_grow_along_the_episodes_axis(tmp_path: Path) -> None:
    text = GOOD.replace("  noise_mm: [2, 6]", "  episodes: [300, 100, 200]")
    (tmp_path / "s.yaml").write_text(text)
    p = plan(load_sweep(tmp_path / "s.yaml"), tmp_path / "out")
    for seed in (0, 1):
        chain = sorted(
            (j for j in p.jobs.values() if j.kind == "collect"
             and j.inputs["first_seed"] == seed * 1_000_000),
            key=lambda j: j.inputs["episodes"],
        )  # fmt: skip
        assert [j.inputs["episodes"] for j in chain] == [100, 200, 300]
        assert [j.needs for j in chain] == [None, chain[0].key, chain[1].key]
        assert [j.units for j in chain] == [100, 100, 100]


def test_the_paper_ablations_are_specified_at_the_paper_sizes() -> None:
    exploration = load_sweep(Path("sweeps/exploration_rate.yaml"))
    assert exploration.grid.p == [0.0, 0.3, 0.6, 0.8, 1.0]
    pose = load_sweep(Path("sweeps/pose_uncertainty.yaml"))
    assert pose.grid.noise_mm == [6, 12] and max(pose.grid.episodes or []) == 1000
    sensing = load_sweep(Path("sweeps/sensing.yaml"))
    assert sensing.grid.sensing == ["ft", "camera", "both"]
    for spec in (exploration, pose, sensing):
        assert spec.grid.seed == [0, 1, 2] and spec.task == "lego_stack"
        assert spec.eval.trials == 1000  # "results on 1000 policy rollouts"
    assert exploration.collect.episodes == sensing.collect.episodes == 500


def test_dry_run_prints_the_plan_and_an_estimate(tmp_path: Path) -> None:
    timings = tmp_path / "earlier"
    timings.mkdir()
    stages = {k: {"s_per_unit": v} for k, v in (("collect", 2.0), ("train", 0.5), ("eval", 10.0))}
    (timings / "timing.json").write_text(json.dumps({"stages": stages}))
    out = tmp_path / "out"
    result = CliRunner().invoke(
        app,
        ["sweep", "sweeps/smoke.yaml", "--out", str(out), "--dry-run",
         "--estimate-from", str(timings)],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "smoke: 2 cells, 6 stage jobs (6 to run)" in result.output
    assert "p=0.6: to run: collect, train, eval" in result.output
    assert "units: 4 episodes, 40 steps, 2 trials" in result.output
    assert "total 48 s on one worker" in result.output  # 4 x 2 s + 40 x 0.5 s + 2 x 10 s
    assert "collect: 4 episodes x 2.0 s" in result.output
    assert not (out / "collect").exists()  # nothing ran


def test_an_invalid_spec_exits_2_with_its_problems(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text(GOOD.replace("sweep: t", "sweep: 'bad name'"))
    result = CliRunner().invoke(app, ["sweep", str(tmp_path / "s.yaml"), "--dry-run"])
    assert result.exit_code == 2
    assert f"s.yaml:{at(GOOD, 'sweep')[0]}:" in result.output


def _outcomes(p: Plan, success: Callable[[dict[str, Any]], float]) -> dict[str, JobOutcome]:
    """Done records as the stages write them, with eval success given per cell."""
    out: dict[str, JobOutcome] = {}
    for cell in p.cells:
        for kind, key in cell.jobs.items():
            job = p.jobs[key]
            metrics: dict[str, Any] = {"episodes": job.inputs.get("episodes"),
                                       "episodes_this_run": job.units}  # fmt: skip
            if kind == "eval":
                metrics.update(success_rate=success(cell.values), trials=2, success_ci95=[0, 1])
            out[key] = JobOutcome(job, {"metrics": metrics, "wall_s": 2.0, "skipped": False})
    return out


def test_the_report_finds_the_rollouts_for_90_percent_and_plots_its_axes(tmp_path: Path) -> None:
    text = GOOD.replace("  noise_mm: [2, 6]", "  noise_mm: [6, 12]\n  episodes: [100, 200]")
    (tmp_path / "s.yaml").write_text(text)
    p = plan(load_sweep(tmp_path / "s.yaml"), tmp_path / "out")
    table = {  # (noise, episodes) -> success of seeds 0 and 1
        (6.0, 100): (0.5, 0.7), (6.0, 200): (0.9, 0.95), (12.0, 100): (0.1, 0.2),
        (12.0, 200): (0.85, 0.97),
    }  # fmt: skip
    outcomes = _outcomes(p, lambda v: table[(v["noise_mm"], v["episodes"])][v["seed"]])
    files = write(p, outcomes, 3.0)
    needed = rollouts_needed(p, groups(p, rows(p, outcomes)))
    # 6 mm: mean 0.925 at 200; 12 mm: mean 0.91 at 200 (0.85 alone would not count)
    assert needed == [{"noise_mm": 6.0, "episodes_for_90": 200},
                      {"noise_mm": 12.0, "episodes_for_90": 200}]  # fmt: skip
    table[(12.0, 200)] = (0.85, 0.9)  # mean 0.875: 12 mm never reaches 90 %
    lower = _outcomes(p, lambda v: table[(v["noise_mm"], v["episodes"])][v["seed"]])
    needed = rollouts_needed(p, groups(p, rows(p, lower)))
    assert needed[1] == {"noise_mm": 12.0, "episodes_for_90": None}
    made = sorted(f.name for f in (tmp_path / "out" / "plots").iterdir())
    assert made == ["success_by_cell.png", "success_vs_rollouts.png"]
    csv_lines = files["csv"].read_text().splitlines()
    assert len(csv_lines) == 1 + 8 and csv_lines[1].startswith("seed=0 episodes=100 noise_mm=6,")
    assert "## Rollouts needed for 90 % success" in files["md"].read_text()
    timing = json.loads(files["timing"].read_text())
    assert timing["stages"]["collect"]["units"] == 100 + 100 + 100 + 100  # grown: 100 new each
    assert timing["sweep_wall_s"] == 3.0


def test_a_sensing_sweep_gets_its_bars(tmp_path: Path) -> None:
    text = GOOD.replace("  noise_mm: [2, 6]", "  sensing: [ft, camera, both]")
    (tmp_path / "s.yaml").write_text(text)
    p = plan(load_sweep(tmp_path / "s.yaml"), tmp_path / "out")
    kinds = [j.kind for j in p.jobs.values()]
    assert kinds.count("collect") == 2 and kinds.count("train") == 6  # one dataset per seed
    camera = next(
        j for j in p.jobs.values() if j.kind == "train" and j.inputs["sensing"] == "camera"
    )
    assert camera.inputs["config"]["use_image"] is True
    assert camera.inputs["config"]["observations"] == ["ctrl_error", "ee_velocity", "prev_action"]
    write(p, _outcomes(p, lambda v: {"ft": 0.5, "camera": 0.4, "both": 1.0}[v["sensing"]]), 1.0)
    assert (tmp_path / "out" / "plots" / "sensing.png").stat().st_size > 1000


def test_one_seed_cells_pool_their_trials_into_a_95_percent_interval(tmp_path: Path) -> None:
    # With one seed min = max; the trials' Wilson interval is the spread worth plotting.
    text = GOOD.replace("  noise_mm: [2, 6]\n  seed: [0, 1]", "  p: [0.3, 0.8]")
    (tmp_path / "s.yaml").write_text(text)
    p = plan(load_sweep(tmp_path / "s.yaml"), tmp_path / "out")
    merged = groups(p, rows(p, _outcomes(p, lambda v: 0.5 if v["p"] == 0.3 else 1.0)))
    low, high = merged[0]["ci95_low"], merged[0]["ci95_high"]
    assert merged[0]["trials"] == 2 and low < 0.5 < high  # 1 of 2 trials: wide
    assert merged[1]["ci95_high"] == 1.0 and merged[1]["ci95_low"] < 0.5  # 2 of 2: still wide
    two = GOOD.replace("  noise_mm: [2, 6]", "  p: [0.3, 0.8]")  # two seeds: pooled, 4 trials
    (tmp_path / "s.yaml").write_text(two)
    p = plan(load_sweep(tmp_path / "s.yaml"), tmp_path / "out")
    pooled = groups(p, rows(p, _outcomes(p, lambda v: 0.5)))
    assert pooled[0]["trials"] == 4 and pooled[0]["ci95_high"] < high  # more trials: narrower


def test_a_folder_another_sweep_holds_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with locked(out):  # as a running `crux sweep` holds it
        result = CliRunner().invoke(
            app, ["sweep", "sweeps/smoke.yaml", "--out", str(out)], env={"MUJOCO_GL": "egl"}
        )
    assert result.exit_code == 2
    assert "another crux sweep is running on this folder" in result.output
    assert not (out / "collect").exists()
