"""Task scenes: objects, randomisation and ground truth added to the cell."""

from __future__ import annotations

from sim.scenes.base import PlacementCheck, Scene, SceneConfig
from sim.scenes.fan_cover import FanCover, FanCoverConfig
from sim.scenes.lego_stack import LegoStack, LegoStackConfig
from sim.scenes.peg_in_hole import PegInHole, PegInHoleConfig
from sim.scenes.shelf_stock import ShelfStock, ShelfStockConfig

SCENES: dict[str, type[Scene]] = {
    FanCover.name: FanCover,
    LegoStack.name: LegoStack,
    PegInHole.name: PegInHole,
    ShelfStock.name: ShelfStock,
}


def make_scene(name: str, **config: object) -> Scene:
    """Instantiate scene `name` with config overrides (validated by its pydantic config)."""
    try:
        cls = SCENES[name]
    except KeyError:
        raise KeyError(f"unknown scene {name!r}; known: {sorted(SCENES)}") from None
    return cls(None, **config)  # every key an override of the scene's default config


__all__ = [
    "SCENES",
    "FanCover",
    "FanCoverConfig",
    "LegoStack",
    "LegoStackConfig",
    "PegInHole",
    "PegInHoleConfig",
    "PlacementCheck",
    "Scene",
    "SceneConfig",
    "ShelfStock",
    "ShelfStockConfig",
    "make_scene",
]
