"""Task scenes: objects, randomisation and ground truth added to the cell."""

from __future__ import annotations

from sim.scenes.base import Outcome, Scene, SceneConfig
from sim.scenes.lego_stack import LegoStack, LegoStackConfig
from sim.scenes.peg_in_hole import PegInHole, PegInHoleConfig

SCENES: dict[str, type[Scene]] = {LegoStack.name: LegoStack, PegInHole.name: PegInHole}


def make_scene(name: str, **config: object) -> Scene:
    """Instantiate scene `name` with config overrides (validated by its pydantic config)."""
    try:
        cls = SCENES[name]
    except KeyError:
        raise KeyError(f"unknown scene {name!r}; known: {sorted(SCENES)}") from None
    return cls(**config)


__all__ = [
    "SCENES",
    "LegoStack",
    "LegoStackConfig",
    "Outcome",
    "PegInHole",
    "PegInHoleConfig",
    "Scene",
    "SceneConfig",
    "make_scene",
]
