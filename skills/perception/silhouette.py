"""Silhouette check: the mesh's outline at a pose, rasterised in the camera, against the mask.

Depth residuals alone let ICP settle on flipped poses or slide by millimetres along flat
faces; the outline tells those apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import trimesh
from numpy.typing import NDArray

SUBPIXEL_BITS = 4
RASTER_BIAS_PX = 0.5
"""cv2 fills every pixel a polygon's edge touches, so a rendered outline lies about half a
pixel outside the true one; measured on the bench views, correcting it halves the error."""


@dataclass(frozen=True)
class SilhouetteShape:
    """A mesh cut into what is cheap to rasterise: the vertices of each convex closed part
    (its outline is the convex hull of its projected vertices: one fill) and the triangles of
    everything else (one fill per front face). A brick of a box and eight studs is nine fills
    instead of ~500."""

    convex_parts: list[NDArray]  # (V_i, 3) vertices, object frame
    triangles: NDArray  # (F, 3, 3) of the non-convex rest
    face_normals: NDArray  # (F, 3)

    @staticmethod
    def from_mesh(mesh: trimesh.Trimesh) -> SilhouetteShape:
        convex: list[NDArray] = []
        rest: list[trimesh.Trimesh] = []
        for part in mesh.split(only_watertight=False):
            closed = part.is_watertight and part.volume > 0
            if closed and part.volume >= 0.999 * part.convex_hull.volume:
                convex.append(np.asarray(part.convex_hull.vertices))
            else:
                rest.append(part)
        tris = np.concatenate([p.triangles for p in rest]) if rest else np.empty((0, 3, 3))
        normals = np.concatenate([p.face_normals for p in rest]) if rest else np.empty((0, 3))
        return SilhouetteShape(convex, np.asarray(tris), np.asarray(normals))

    def render(
        self, T_camera_object: NDArray, K: NDArray, shape: tuple[int, int]
    ) -> NDArray[np.bool_]:
        """Pixels covered by the mesh at T_camera_object (OpenCV camera, intrinsics K)."""
        R, t = T_camera_object[:3, :3], T_camera_object[:3, 3]
        image = np.zeros(shape, np.uint8)
        for vertices in self.convex_parts:
            cam = vertices @ R.T + t
            if (cam[:, 2] > 1e-3).all():
                hull = cv2.convexHull(_to_fixed(cam, K))
                cv2.fillConvexPoly(image, hull, 1, lineType=cv2.LINE_8, shift=SUBPIXEL_BITS)
        if len(self.triangles):
            # Front faces of a closed mesh cover its silhouette; each triangle is filled on its
            # own, as cv2.fillPoly XORs overlaps.
            cam = self.triangles @ R.T + t  # (F, 3, 3)
            facing = np.einsum("fj,fj->f", self.face_normals @ R.T, cam.mean(axis=1)) < 0
            for tri in cam[facing & (cam[:, :, 2] > 1e-3).all(axis=1)]:
                cv2.fillConvexPoly(
                    image, _to_fixed(tri, K), 1, lineType=cv2.LINE_8, shift=SUBPIXEL_BITS
                )
        return image.astype(bool)


def _to_fixed(cam: NDArray, K: NDArray) -> NDArray[np.int32]:
    """Camera-frame points -> pixel coordinates in cv2's fixed point (SUBPIXEL_BITS)."""
    uv = cam[:, :2] / cam[:, 2:3] * K[[0, 1], [0, 1]] + K[[0, 1], [2, 2]]
    return np.round(uv * (1 << SUBPIXEL_BITS)).astype(np.int32)


def iou(a: NDArray[np.bool_], b: NDArray[np.bool_]) -> float:
    union = np.count_nonzero(a | b)
    return float(np.count_nonzero(a & b) / union) if union else 0.0


class OutlineTarget:
    """The mask's signed distance field (pixels, > 0 outside), for pulling the mesh outline
    onto the mask's outline; computed once per estimate on a crop around the mask."""

    gy: NDArray[np.float32]  # the field's gradient along rows and columns
    gx: NDArray[np.float32]

    def __init__(self, mask: NDArray[np.bool_], margin: int = 40) -> None:
        ys, xs = np.nonzero(mask)
        h, w = mask.shape
        self.image_shape = (h, w)
        self.x0, self.y0 = max(int(xs.min()) - margin, 0), max(int(ys.min()) - margin, 0)
        x1, y1 = min(int(xs.max()) + margin + 1, w), min(int(ys.max()) + margin + 1, h)
        crop = mask[self.y0 : y1, self.x0 : x1].astype(np.uint8)
        self.sdf = _signed_distance(crop)
        gy, gx = np.gradient(self.sdf)
        self.gy, self.gx = np.asarray(gy), np.asarray(gx)

    def sample(self, uv: NDArray) -> tuple[NDArray, NDArray]:
        """Bilinear SDF values (N,) and gradients (N, 2) at full-image pixel coordinates."""
        x = np.clip(uv[:, 0] - self.x0, 0, self.sdf.shape[1] - 1.001)
        y = np.clip(uv[:, 1] - self.y0, 0, self.sdf.shape[0] - 1.001)
        xi, yi = x.astype(int), y.astype(int)
        fx, fy = x - xi, y - yi

        def bilinear(a: NDArray) -> NDArray:
            return (
                a[yi, xi] * (1 - fx) * (1 - fy)
                + a[yi, xi + 1] * fx * (1 - fy)
                + a[yi + 1, xi] * (1 - fx) * fy
                + a[yi + 1, xi + 1] * fx * fy
            )

        return bilinear(self.sdf), np.column_stack([bilinear(self.gx), bilinear(self.gy)])

    def own_offset(self, rendered: NDArray[np.bool_], uv: NDArray) -> NDArray:
        """Each point's signed distance to the rendered outline (same crop), so that a sample
        that lies 1 px inside its own outline is asked to lie 1 px inside the mask's. The points
        are front-facing samples, so they lie inside their own render: only the inside
        distance is needed."""
        h, w = self.sdf.shape
        crop = rendered[self.y0 : self.y0 + h, self.x0 : self.x0 + w].astype(np.uint8)
        sdf = -cv2.distanceTransform(crop, cv2.DIST_L2, 5)
        x = np.clip(np.round(uv[:, 0] - self.x0).astype(int), 0, w - 1)
        y = np.clip(np.round(uv[:, 1] - self.y0).astype(int), 0, h - 1)
        return sdf[y, x] + RASTER_BIAS_PX


def _signed_distance(binary: NDArray[np.uint8]) -> NDArray[np.float32]:
    outside = cv2.distanceTransform((binary == 0).astype(np.uint8), cv2.DIST_L2, 5)
    inside = cv2.distanceTransform(binary, cv2.DIST_L2, 5)
    return (outside - inside).astype(np.float32)
