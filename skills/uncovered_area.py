"""Look straight down on a placed part with the wrist depth camera and measure how much of the
target's top is still in view around it.

A part seated a stud pitch (8 mm) over, or turned a quarter on the target, lies at the seated
height like a seated one, so a touch on its top cannot tell them apart; but it leaves part of
the target's top uncovered (8 x 16 mm of a LEGO 2x4 at the least) where a seated part covers
it all. From above, that top is a surface at its own height in the target's frame, which no
seated part shows: the part's top is higher and the target's sides face away from a camera
over the part. The camera is brought over the point first (optical axis down, from the
current camera-to-TCP transform, so any rigid wrist mount works): the tilted wrist view sees
the target's sides and hides what lies behind the part.
"""

from __future__ import annotations

import numpy as np

from skills.motion import CartesianMove
from skills.perception.depth_cloud import masked_points
from skills.robot import Pose, Robot
from skills.skill import RUNNING, Result, Skill, failure, success

CELL = 0.001  # m: the area is counted in 1 mm squares of the target's plane (~4 pixels each)
# Share of the disc around the touch that the view must show at all: an empty frame (a dropped
# or blanked camera frame has no valid depth) shows no uncovered top either, and would pass.
# A full view shows 96-98 % of it (the rest: squares no pixel centre falls in).
MIN_SEEN = 0.5


def camera_over(camera: Pose, point: np.ndarray, height: float) -> Pose:
    """A camera pose `height` above `point`, optical axis straight down, its image x the
    current one's turned level (the view keeps the wrist's yaw)."""
    z = np.array([0.0, 0.0, -1.0])
    x = camera.rotation[:, 0].copy()
    x[2] = 0.0
    x /= np.linalg.norm(x)
    return Pose.from_rotation(np.column_stack([x, np.cross(z, x), z]), point - height * z)


class UncoveredArea(Skill):
    def __init__(self, robot: Robot, mover: CartesianMove, camera: str = "wrist") -> None:
        super().__init__(robot)
        self.mover = mover
        self.camera = camera

    def start(
        self,
        centre: np.ndarray,
        frame: Pose,
        band: tuple[float, float],
        radius: float,
        max_area: float,
        view_height: float,
        speed: float,
    ) -> None:
        """`centre`: a point on the part's top (base frame); `frame`: the target's pose;
        `band`: (low, high) m in that frame where its uncovered top would be seen; an area
        above `max_area` m^2 within `radius` of `centre` fails."""
        now = self.robot.state().ee_pose
        cam = self.robot.capture(self.camera).camera_pose
        self._centre, self._frame, self._band = np.asarray(centre, float), frame, band
        self._radius, self._max_area = radius, max_area
        view = camera_over(cam, self._centre, view_height) @ (now.inv() @ cam).inv()
        # loose: the depth is read in the pose the camera reports, and a tilted part or the
        # compliant arm's sag may leave the view a millimetre off (1.1 mm, 1.3 deg seen)
        self.mover.start(view, speed=speed, tolerance=0.005, rot_tolerance=0.05)

    def tick(self) -> Result:
        moved = self.mover.tick()
        if not moved.done:
            return RUNNING
        if moved.status.value == "failure":
            return failure(f"cannot reach the view over the part: {moved.reason}")
        shot = self.robot.capture(self.camera)
        points = masked_points(shot, np.ones(shot.depth.shape, bool), erode_px=0)
        points = points[np.hypot(*(points[:, :2] - self._centre[:2]).T) < self._radius]
        disc = np.pi * self._radius**2
        shown = _area(points)
        if shown < MIN_SEEN * disc:
            return failure(
                f"the view shows depth on {shown * 1e6:.0f} of the {disc * 1e6:.0f} mm^2 within "
                f"{self._radius * 1e3:.0f} mm of the part's top (a dropped or blank frame?): "
                "cannot tell whether the part covers the target"
            )
        T = self._frame.inv().matrix()
        z = points @ T[2, :3] + T[2, 3]  # height in the target's frame
        low, high = self._band
        layer = points[(z > low) & (z < high)]
        area = _area(layer)
        seen = (
            f"{area * 1e6:.0f} mm^2 at {low * 1e3:.1f}-{high * 1e3:.1f} mm in the target's "
            f"frame within {self._radius * 1e3:.0f} mm of the part's top"
        )
        if area > self._max_area:
            return failure(
                f"the target's top is uncovered: {seen} (> {self._max_area * 1e6:.0f}): the part "
                "lies a stud pitch over, turned or beside its seat"
            )
        return success(f"covered: {seen}")


def _area(points: np.ndarray) -> float:
    """m^2 of the CELL squares of the xy plane that hold at least one of `points`."""
    return len(np.unique(np.floor(points[:, :2] / CELL).astype(int), axis=0)) * CELL**2
