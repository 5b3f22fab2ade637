"""The F/T bias leaves (skills/ft_drift.py): `tare` tares in free space and checks for drift
before contact work; `unloaded` checks, lifted clear of a touch, that the touch was contact."""

from __future__ import annotations

from pydantic import Field

from behaviours.leaf import LeafConfig
from behaviours.registry import leaf
from behaviours.skill_leaf import MoveLeaf
from skills.ft_drift import DriftCheck, UnloadedCheck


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


class UnloadedConfig(LeafConfig):
    hold: float = Field(0.2, gt=0.0, le=5.0, description="s held still while reading")
    max_force: float = Field(
        1.5, gt=0.0, le=100.0, description="N the tared reading may show with nothing touching"
    )


@leaf("unloaded")
class Unloaded(MoveLeaf[UnloadedConfig, UnloadedCheck]):
    """Check, lifted clear of a touch: hold still `hold` s and FAIL when the tared F/T reads
    more than `max_force` N (median), or NaN: the bias moved after the tare, so the touch may
    have stopped in free space and a height read from it proves nothing. Place it between the
    touch (`approach_until_contact`) and a lift of a few mm, before `seat_height`."""

    Config = UnloadedConfig

    def make(self) -> UnloadedCheck:
        return UnloadedCheck(self.robot)

    def begin(self) -> str:
        self.skill.start(self.config.hold, self.config.max_force)
        return ""
