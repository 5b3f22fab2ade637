"""Reachability and joint-limit check of a TCP target with mink IK, before any motion.

Differential IK (mink, daqp) from the robot's current joints towards the target, with the
joint limits of the robot description as constraints: a target it cannot reach within
tolerance, or only at a joint limit, is rejected with the residual in the reason. The model is
the arm's MJCF named by the task spec (`robot.description`), not the simulator's scene.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import mink
import mujoco
import numpy as np

from skills.robot import Pose

N_ARM = 7


@dataclass(frozen=True)
class Reach:
    ok: bool
    q: np.ndarray  # arm joints at the end of the IK
    position_error: float  # m
    rotation_error: float  # rad
    reason: str = ""


@cache
def _model(description: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(description)


class ReachabilityChecker:
    """IK on the robot description: can the TCP reach `target` from joints `q`?"""

    def __init__(
        self,
        description: str,
        tcp_site: str = "tcp",
        tolerance: tuple[float, float] = (1e-3, 0.01),
        limit_margin: float = 0.01,
        iterations: int = 150,
    ) -> None:
        self.model = _model(description)
        self.site = tcp_site
        self.tolerance = tolerance
        self.margin = limit_margin
        self.iterations = iterations
        self.configuration = mink.Configuration(self.model)
        self.task = mink.FrameTask(tcp_site, "site", position_cost=1.0, orientation_cost=0.5)
        self.limits = [mink.ConfigurationLimit(self.model)]
        self.lower = self.model.jnt_range[:N_ARM, 0]
        self.upper = self.model.jnt_range[:N_ARM, 1]

    def check(self, q: np.ndarray, target: Pose) -> Reach:
        q0 = self.configuration.q.copy()
        q0[:N_ARM] = np.clip(q, self.lower, self.upper)
        self.configuration.update(q0)
        self.task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3(target.q), target.p))
        dt = 0.05
        for _ in range(self.iterations):
            err = self.task.compute_error(self.configuration)
            if np.linalg.norm(err[:3]) < self.tolerance[0] / 4 and np.linalg.norm(err[3:]) < 1e-3:
                break
            v = mink.solve_ik(
                self.configuration, [self.task], dt, "daqp", damping=1e-3, limits=self.limits
            )
            self.configuration.integrate_inplace(v, dt)
        err = self.task.compute_error(self.configuration)
        pe, re = float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:]))
        qe = self.configuration.q[:N_ARM].copy()
        if pe > self.tolerance[0] or re > self.tolerance[1]:
            near = np.minimum(qe - self.lower, self.upper - qe) < self.margin
            joints = [int(i) + 1 for i in np.flatnonzero(near)]
            why = f"joints {joints} at their limits" if joints else "out of reach"
            short = f"{pe * 1e3:.1f} mm / {np.degrees(re):.1f} deg"
            return Reach(False, qe, pe, re, f"IK ends {short} short of the target ({why})")
        near = np.minimum(qe - self.lower, self.upper - qe) < self.margin
        if near.any():
            joints = [int(i) + 1 for i in np.flatnonzero(near)]
            return Reach(False, qe, pe, re, f"reachable only with joints {joints} at their limits")
        return Reach(True, qe, pe, re)
