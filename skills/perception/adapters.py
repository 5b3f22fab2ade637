"""The perception factory: the task spec's `perception.adapter` decides who segments and
estimates poses. Only the `oracle` adapter reads simulator ground truth (through the robot's
`ground_truth`, which only the simulated robot has)."""

from __future__ import annotations

from skills.perception.types import PoseEstimator, Segmenter
from skills.robot import Robot
from skills.task_spec import TaskSpec


def make_perception(spec: TaskSpec, robot: Robot, seed: int) -> tuple[Segmenter, PoseEstimator]:
    """(Segmenter, PoseEstimator) for `spec.perception`; `seed` seeds the oracle's noise."""
    p = spec.perception
    if p.adapter == "classical":
        from skills.perception.classical import classical_backend

        return classical_backend()
    if p.adapter == "service":
        from skills.perception.service import PerceptionClient

        assert p.url is not None  # the spec validator requires it
        client = PerceptionClient(p.url)
        return client, client
    from skills.perception.oracle import OracleAdapter

    truth = getattr(robot, "ground_truth", None)
    if truth is None:
        raise ValueError("the oracle adapter needs a simulated robot (it reads ground truth)")
    objects = {o.prompt: name for name, o in spec.objects.items()}
    oracle = OracleAdapter(ground_truth=truth, noise=p.noise, seed=seed, objects=objects)
    return oracle, oracle
