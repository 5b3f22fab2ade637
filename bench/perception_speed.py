"""Accuracy and time per estimate of the classical perception adapter, on one CPU core.

Fine views (camera 9-11 cm from the object) of a LEGO-2x4-like brick and a 20 mm square peg
in random upright poses, MuJoCo renders with D405-like depth noise (tests/perception_scene).
Issue 4's bar: within 1 mm and 3.3 degrees in >= 90 % of trials, <= 1 s per estimate.
Rows: no prior; a prior off by 3 mm / 5 degrees (a coarse estimate); coarse views at 30 cm
for context; the same fine estimates through the HTTP service on loopback; and the simulated
cell's own wrist camera (sim/, 224x224) with the hand above the pick object.

    MUJOCO_GL=egl .venv/bin/python bench/perception_speed.py [--trials 25] [--seed 0]
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"  # one core, before numpy loads its BLAS

import argparse  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import perception_scene as ps  # noqa: E402

from skills.perception.classical import ClassicalPoseEstimator  # noqa: E402
from skills.perception.colour_segmentation import ColourSegmenter  # noqa: E402
from skills.perception.service import PerceptionClient  # noqa: E402
from skills.perception.service_server import make_server, serve_in_thread  # noqa: E402
from skills.perception.types import PoseEstimator  # noqa: E402
from skills.robot import Pose  # noqa: E402


def _perturbed(truth: Pose, rng: np.random.Generator, mm: float, deg: float) -> Pose:
    """The truth moved `mm` in a random direction and turned `deg` about a random axis."""
    d = rng.normal(size=3)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    turn = Pose.from_rotation(_axis_angle(axis, np.deg2rad(deg)))
    return Pose(truth.p + mm * 1e-3 * d / np.linalg.norm(d), (turn @ truth).q)


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def run_row(
    estimator: PoseEstimator,
    scene: ps.FineViewScene,
    trials: int,
    seed: int,
    distance: float,
    prior: bool,
) -> dict[str, float]:
    obj, seg, rng = scene.target, ColourSegmenter(), np.random.default_rng(seed)
    errs, times, cpu, hits, flagged = [], [], [], 0, 0
    for k in range(trials):
        view = scene.random_view(seed * 1000 + k, distance=distance)
        masks = seg.segment(view.frame.rgb, obj.prompt)
        if not masks:
            errs.append((np.inf, np.inf))
            continue
        p = _perturbed(view.truth, rng, 3.0, 5.0) if prior else None
        t0, c0 = time.perf_counter(), time.process_time()
        est = estimator.estimate(view.frame, masks[0], obj.mesh, prior=p)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        err = ps.pose_error(est.pose, view.truth, obj.symmetries)
        errs.append(err)
        hits += ps.within(err)
        flagged += not est.accepted
    e = np.array(errs)
    return {
        "hit": hits / trials,
        "mm50": float(np.median(e[:, 0]) * 1e3),
        "mm90": float(np.percentile(e[:, 0], 90) * 1e3),
        "deg50": float(np.degrees(np.median(e[:, 1]))),
        "deg90": float(np.degrees(np.percentile(e[:, 1], 90))),
        "flagged": flagged,
        "t50": float(np.median(times)),
        "t95": float(np.percentile(times, 95)),
        "tmax": float(np.max(times)),
        "c50": float(np.median(cpu)),
        "cmax": float(np.max(cpu)),
    }


def run_sim_cell(scene_name: str, obj: str, prompt: str, height: float, trials: int) -> str:
    """The same estimate on the simulated cell's wrist camera, hand `height` above the object."""
    from sim.scenes import make_scene
    from sim.sim_robot import SimRobot
    from skills.perception.mesh_model import build_mesh_model
    from skills.robot import CartesianCommand

    scene = make_scene(scene_name)
    robot = SimRobot(scene=scene, seed=0)
    mesh = scene.object_mesh(obj)
    syms = [Pose.from_matrix(S) for S in build_mesh_model(mesh).symmetries]
    estimator, seg = ClassicalPoseEstimator(), ColourSegmenter()
    errs, times, cpu, dists = [], [], [], []
    for seed in range(trials + 1):
        robot.reset(seed=seed)
        truth = robot.ground_truth.object_pose(obj)
        robot.command(
            CartesianCommand(target=Pose(truth.p + [0, 0, height], robot.state().ee_pose.q))
        )
        for _ in range(30):
            robot.step()
        frame = robot.capture("wrist")
        masks = seg.segment(frame.rgb, prompt)
        t0, c0 = time.perf_counter(), time.process_time()
        est = estimator.estimate(frame, masks[0], mesh) if masks else None
        if seed == 0:
            continue  # the first call builds the mesh model
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        dists.append(np.linalg.norm(frame.camera_pose.p - truth.p))
        errs.append(ps.pose_error(est.pose, truth, syms) if est else (np.inf, np.inf))
    robot.close()
    e = np.array(errs)
    hit = np.mean([ps.within(tuple(x)) for x in e])
    return (
        f"| {obj} | classical | sim cell wrist 224x224, {np.mean(dists) * 100:.0f} cm | none "
        f"| {trials} | {hit * 100:.0f} % | {np.median(e[:, 0]) * 1e3:.3f} "
        f"| {np.percentile(e[:, 0], 90) * 1e3:.3f} | {np.degrees(np.median(e[:, 1])):.2f} "
        f"| {np.degrees(np.percentile(e[:, 1], 90)):.2f} | - | {np.median(times):.2f} "
        f"| {np.percentile(times, 95):.2f} | {np.max(times):.2f} | {np.median(cpu):.2f} "
        f"| {np.max(cpu):.2f} |"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=25)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

    server = make_server("classical", "127.0.0.1", 0)
    serve_in_thread(server)
    adapters: dict[str, PoseEstimator] = {
        "classical": ClassicalPoseEstimator(),
        "service (loopback)": PerceptionClient(server.url),
    }
    rows = [
        ("classical", 0.10, False, args.trials),
        ("classical", 0.10, True, args.trials),
        ("classical", 0.30, False, max(args.trials // 2, 5)),
        ("service (loopback)", 0.10, False, max(args.trials // 2, 5)),
    ]
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cpus, python "
        f"{platform.python_version()}; 1 core (affinity {sorted(os.sched_getaffinity(0))}), "
        f"seed {args.seed}"
    )
    print(
        "| object | adapter | view | prior | trials | within 1 mm & 3.3 deg | median mm | p90 mm "
        "| median deg | p90 deg | flagged | wall s/estimate median | p95 | max "
        "| CPU s median | CPU s max |"
    )
    print("|---" * 16 + "|")
    warmup: dict[str, float] = {}
    for make, other in ((ps.brick, ps.peg), (ps.peg, ps.brick)):
        scene = ps.FineViewScene(make(), other())
        warm = scene.random_view(10**6)
        mask = ColourSegmenter().segment(warm.frame.rgb, scene.target.prompt)[0]
        for name, estimator in adapters.items():  # the first call builds the mesh model
            t0 = time.perf_counter()
            estimator.estimate(warm.frame, mask, scene.target.mesh)
            warmup[f"{scene.target.name}, {name}"] = time.perf_counter() - t0
        for adapter, distance, prior, trials in rows:
            r = run_row(adapters[adapter], scene, trials, args.seed, distance, prior)
            print(
                f"| {scene.target.name} | {adapter} | {distance * 100:.0f} cm "
                f"| {'3 mm/5 deg' if prior else 'none'} | {trials} | {r['hit'] * 100:.0f} % "
                f"| {r['mm50']:.3f} | {r['mm90']:.3f} | {r['deg50']:.2f} | {r['deg90']:.2f} "
                f"| {r['flagged']} | {r['t50']:.2f} | {r['t95']:.2f} | {r['tmax']:.2f} "
                f"| {r['c50']:.2f} | {r['cmax']:.2f} |",
                flush=True,
            )
    for args_cell in (
        ("lego_stack", "brick", "red brick", 0.05),
        ("peg_in_hole", "peg", "orange peg", 0.08),
    ):
        print(run_sim_cell(*args_cell, trials=max(args.trials // 3, 3)), flush=True)
    print(
        "first estimate of a new mesh (builds its model): "
        + ", ".join(f"{k} {v:.2f} s" for k, v in warmup.items())
    )
    server.shutdown()


if __name__ == "__main__":
    main()
