"""Every perception backend, once: its name, what it is, where it runs and how it is built.

A backend is a (Segmenter, PoseEstimator) pair. It runs in process when a task spec names it
as `perception.adapter` (`make_perception`), or behind `crux perception serve --backend`
(`serve`, for a GPU host), or both. The task spec's validation, the service server and the
CLI all read `BACKENDS`; adding a backend is one entry here and its module.

This module imports no backend: each factory imports its own on first use, so `crux --help`,
`crux validate` and `crux show` load neither OpenCV nor torch.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from skills.perception.types import PoseEstimator, Segmenter
    from skills.robot import Robot
    from skills.task_spec import TaskSpec

    Pair = tuple[Segmenter, PoseEstimator]


@dataclass(frozen=True)
class Backend:
    """One table row. `adapter(spec, robot, seed)` builds it in process (None: only
    served); `serve(model_dir)` builds it for the service (None: never served); `needs` is
    what it needs beyond the base install, for help texts."""

    summary: str
    adapter: Callable[[TaskSpec, Robot, int], Pair] | None = None
    serve: Callable[[Path | None], Pair] | None = None
    needs: str = ""


def _classical() -> Pair:
    from skills.perception.classical import classical_backend

    return classical_backend()


def _oracle(spec: TaskSpec, robot: Robot, seed: int) -> Pair:
    from skills.perception.oracle import OracleAdapter

    truth = getattr(robot, "ground_truth", None)
    if truth is None:
        raise ValueError("the oracle adapter needs a simulated robot (it reads ground truth)")
    objects = {o.prompt: name for name, o in spec.objects.items()}
    oracle = OracleAdapter(ground_truth=truth, noise=spec.perception.noise, seed=seed,
                           objects=objects)  # fmt: skip
    return oracle, oracle


def _service(spec: TaskSpec, robot: Robot, seed: int) -> Pair:
    from skills.perception.service import PerceptionClient

    assert spec.perception.url is not None  # the spec validator requires it
    client = PerceptionClient(spec.perception.url)
    return client, client


def _foundationpose(model_dir: Path | None) -> Pair:
    from skills.perception.colour_segmentation import ColourSegmenter
    from skills.perception.foundationpose import FoundationPoseEstimator

    return ColourSegmenter(), FoundationPoseEstimator()


def _sam3(model_dir: Path | None) -> Pair:
    """SAM3 masks from the prompt, poses by the classical registration (CPU)."""
    from skills.perception.classical import ClassicalPoseEstimator
    from skills.perception.sam3 import Sam3Segmenter

    if model_dir is None:
        raise RuntimeError("the sam3 backend needs --model DIR (a local SAM3 model folder)")
    try:
        return Sam3Segmenter(model_dir), ClassicalPoseEstimator()
    except (ImportError, OSError, ValueError) as e:
        raise RuntimeError(str(e)) from e


BACKENDS: dict[str, Backend] = {
    "classical": Backend(
        "colour segmentation + registration to the mesh, weight-free (CPU)",
        adapter=lambda spec, robot, seed: _classical(),
        serve=lambda model_dir: _classical(),
    ),
    "oracle": Backend(
        "simulator ground truth plus the spec's noise model (simulated robot only)",
        adapter=_oracle,
    ),
    "service": Backend("a client of `crux perception serve` at the spec's `url`", _service),
    "sam3": Backend(
        "SAM3 masks from a local model folder, classical registration",
        serve=_sam3,
        needs="the sam3 extra (transformers) and --model DIR",
    ),
    "foundationpose": Backend(
        "colour masks, FoundationPose poses",
        serve=_foundationpose,
        needs="CUDA and NVlabs/FoundationPose on PYTHONPATH",
    ),
}
ADAPTERS = tuple(name for name, b in BACKENDS.items() if b.adapter is not None)
SERVED = tuple(name for name, b in BACKENDS.items() if b.serve is not None)


def unknown_adapter(name: object) -> str:
    """Why `name` is no task spec adapter, and which one was meant."""
    expected = ", ".join(f"'{n}'" for n in ADAPTERS[:-1]) + f" or '{ADAPTERS[-1]}'"
    why = f"Input should be {expected}"
    if name in SERVED:
        serve = f"`crux perception serve --backend {name}`"
        return f"{why} (serve '{name}' with {serve} and use adapter 'service' with its `url`)"
    close = difflib.get_close_matches(name, ADAPTERS, n=1) if isinstance(name, str) else []
    return f"{why} (did you mean '{close[0]}'?)" if close else why


def make_perception(spec: TaskSpec, robot: Robot, seed: int) -> Pair:
    """(Segmenter, PoseEstimator) for `spec.perception.adapter`; `seed` seeds the oracle's
    noise. Only the `oracle` reads simulator ground truth (through the robot's
    `ground_truth`, which only the simulated robot has)."""
    build = BACKENDS[spec.perception.adapter].adapter
    assert build is not None  # the spec validator admits only ADAPTERS
    return build(spec, robot, seed)


def serve_backend(name: str, model_dir: Path | None) -> Pair:
    """The pair `crux perception serve --backend NAME` serves; `model_dir` the local model
    folder of a backend with weights (sam3)."""
    backend = BACKENDS.get(name)
    if backend is None or backend.serve is None:
        where = " (it runs in process only)" if backend else ""
        raise ValueError(f"unknown backend {name!r}{where}; choose one of {sorted(SERVED)}")
    return backend.serve(model_dir)
