"""Depth back-projection: the masked pixels of an RGB-D frame as points in the base frame."""

from __future__ import annotations

from typing import cast

import cv2
import numpy as np
from numpy.typing import NDArray

from skills.robot import RGBDFrame


def masked_points(frame: RGBDFrame, mask: NDArray[np.bool_], erode_px: int = 2) -> NDArray:
    """(N, 3) base-frame points of the valid depth pixels inside `mask`.

    The mask is eroded first: boundary pixels mix object and background depth (and the
    colour threshold's edge is uncertain by a pixel), and one such point is worth millimetres.
    """
    if mask.shape != frame.depth.shape:
        raise ValueError(f"mask shape {mask.shape} does not match depth {frame.depth.shape}")
    m = mask.astype(np.uint8)
    if erode_px > 0:
        kernel = np.ones((2 * erode_px + 1, 2 * erode_px + 1), np.uint8)
        m = cast(NDArray[np.uint8], cv2.erode(m, kernel))  # cv2's stubs drop the dtype
    v, u = np.nonzero(m & (frame.depth > 0))
    z = frame.depth[v, u].astype(np.float64)
    K = frame.K
    cam = np.column_stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z])
    T = frame.camera_pose.matrix()
    return cam @ T[:3, :3].T + T[:3, 3]


def support_height(
    frame: RGBDFrame, mask: NDArray[np.bool_], ring_px: tuple[int, int] = (6, 20)
) -> float | None:
    """Height (base z, m) of a level surface right around the mask, or None if there is none.

    Table-top hypotheses assume the object rests on something; where the pixels in a ring
    outside the mask are a level plane, a pose that sinks the object into it is not physical.
    """
    m = mask.astype(np.uint8)
    inner = cv2.dilate(m, np.ones((2 * ring_px[0] + 1,) * 2, np.uint8))
    outer = cv2.dilate(m, np.ones((2 * ring_px[1] + 1,) * 2, np.uint8))
    ring = (outer > 0) & (inner == 0)
    points = masked_points(frame, ring, erode_px=0)
    if len(points) < 100:
        return None
    z = points[:, 2]
    level = float(np.median(z))
    # Most of the ring within 3 mm of its median (3 sigma of D405 noise at 30 cm): a surface.
    return level if np.mean(np.abs(z - level) < 0.003) > 0.8 else None
