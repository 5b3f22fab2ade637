"""The `tare` leaf: the F/T tared in free space and checked for drift (skills/ft_drift.py)."""

from __future__ import annotations

from pydantic import Field

from behaviours.leaf import LeafConfig
from behaviours.registry import leaf
from behaviours.skill_leaf import MoveLeaf
from skills.ft_drift import DriftCheck


class TareConfig(LeafConfig):
    hold: float = Field(0.3, gt=0.0, le=5.0, description="s held still after the tare")
    max_drift: float = Field(1.5, gt=0.0, le=100.0, description="N/s the tared reading may move")


@leaf("tare")
class Tare(MoveLeaf[TareConfig, DriftCheck]):
    """Tare the F/T where nothing touches the tool, hold still `hold` s, and FAIL when the
    tared reading moved faster than `max_drift` N/s: a drifting bias would fake the next first
    contact (seat travel counted from too high). Place it in free space just before the
    approach that looks for contact; FAILURE also on NaN readings."""

    Config = TareConfig

    def make(self) -> DriftCheck:
        return DriftCheck(self.robot)

    def begin(self) -> str:
        self.skill.start(self.config.hold, self.config.max_drift)
        return ""
