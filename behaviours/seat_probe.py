"""The `seat_height` leaf: a seat check from a touch on the released part, not from the grasp.

The checks during the insert (`seated`, the inserts' own) count travel since the first contact
while the part is held, so a faked first contact (a drifting F/T bias) or a part sliding in
the fingers passes them. Touched from above once released, a seated part's top lies at a
fixed height in the target's frame whatever happened before; one left on the stud tops, tilted
or dropped does not.
"""

from __future__ import annotations

from typing import ClassVar

from py_trees.common import Status
from pydantic import Field

from behaviours.leaf import LeafConfig, ObjectName
from behaviours.manipulation import CONTACT_KEY
from behaviours.ports import Input, Port
from behaviours.registry import leaf
from behaviours.skill_leaf import SkillLeaf, pose_key
from skills.robot import Pose


class SeatHeightConfig(LeafConfig):
    target: ObjectName = Field(description="the object the part was inserted into")
    height: float = Field(
        ge=-0.5, le=0.5, description="m: the TCP's z in the target's frame at a touch on the "
        "seated part's top (measured on seated trials)",
    )  # fmt: skip
    tolerance: float = Field(0.0008, gt=0.0, le=0.01, description="m either side of `height`")


@leaf("seat_height")
class SeatHeight(SkillLeaf[SeatHeightConfig]):
    """Check: SUCCESS when the last `approach_until_contact` touched within `tolerance` of
    `height` in the target's estimated frame (put it after the release, behind a touch on the
    part's top with the fingers shut). FAILURE above (the part proud, on the studs, tilted,
    or a contact faked early) or below (nothing where the part should be), naming both
    heights; FAILURE without a contact or a target estimate."""

    Config = SeatHeightConfig
    ports: ClassVar[tuple[Port, ...]] = (
        Input("target_pose", pose_key("{target}"), "the target's estimated pose"),
        Input("contact", CONTACT_KEY, "the TCP pose at the touch on the part's top"),
    )

    def update(self) -> Status:
        c = self.config
        target = self.object_pose(c.target)
        if target is None:
            return self.fail(f"'{c.target}' has not been detected (no pose on the blackboard)")
        try:
            contact: Pose = self.read(CONTACT_KEY)
        except KeyError:
            return self.fail("no contact recorded (touch the part with approach_until_contact)")
        z = float(target.inv().apply(contact.p)[2])
        off = z - c.height
        self.feedback_message = (
            f"touched {z * 1e3:.2f} mm above {c.target}, {off * 1e3:+.2f} mm from seated"
        )
        if abs(off) > c.tolerance:
            side = "proud: on the studs, tilted or a faked contact" if off > 0 else "too low"
            return self.fail(f"not seated: {self.feedback_message} ({side})")
        return Status.SUCCESS
