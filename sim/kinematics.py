"""The pinocchio model of the FR3, built from the very MJCF file the simulator runs.

For kinematics and dynamics outside the simulation loop (IK seeds, reachability checks,
analysis). It has the 9 joints of `fr3.xml` (7 arm, 2 finger slides); sites become frames, so
`tcp`, `flange` and `ft_sensor` are available by name.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from sim.cell import FR3_XML
from skills.robot import Pose

N_ARM = 7


@cache
def fr3_model() -> pin.Model:
    """The pinocchio model of `sim/assets/fr3.xml` (built once per process)."""
    return pin.buildModelFromMJCF(str(FR3_XML))


class Fr3Kinematics:
    """Forward kinematics and Jacobians of a frame of the FR3 (the TCP by default)."""

    def __init__(self, frame: str = "tcp") -> None:
        self.model = fr3_model()
        self.data = self.model.createData()
        if not self.model.existFrame(frame):
            raise KeyError(f"no frame {frame!r} in {FR3_XML.name}")
        self.frame_id = self.model.getFrameId(frame)

    def _q(self, q: NDArray, finger_width: float) -> NDArray:
        q = np.asarray(q, dtype=float)
        if q.shape == (N_ARM,):
            q = np.concatenate([q, [finger_width / 2] * 2])
        if q.shape != (self.model.nq,):
            raise ValueError(f"q must have {N_ARM} or {self.model.nq} entries, got {q.shape}")
        return q

    def pose(self, q: NDArray, finger_width: float = 0.08) -> Pose:
        """The frame's pose in the base frame for joint positions `q`."""
        q = self._q(q, finger_width)
        pin.framesForwardKinematics(self.model, self.data, q)
        T = self.data.oMf[self.frame_id]
        return Pose.from_rotation(T.rotation, T.translation.copy())

    def jacobian(self, q: NDArray, finger_width: float = 0.08) -> NDArray:
        """6 x 7 (linear; angular) Jacobian of the frame, base-frame axes, arm joints only."""
        q = self._q(q, finger_width)
        J = pin.computeFrameJacobian(
            self.model, self.data, q, self.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return J[:, :N_ARM].copy()
