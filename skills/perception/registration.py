"""Mesh-to-cloud registration: batched point-to-plane ICP and an outline-guided fine stage.

All poses here are 4x4 T_object_base (base -> object): the data cloud is moved into the
object frame, where the mesh samples and their k-d tree live, so the tree is built once per
mesh. Many hypotheses are iterated together as one array so that a table-top search over
~200 starting rotations costs a few k-d tree queries rather than a Python loop.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from skills.perception.mesh_model import MeshModel
from skills.perception.silhouette import OutlineTarget

Mat = NDArray[np.float64]


def _skew(v: Mat) -> Mat:
    """(..., 3) -> (..., 3, 3) cross-product matrices."""
    z = np.zeros(v.shape[:-1])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack(
        [np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2
    )


def twist_to_matrix(delta: Mat) -> Mat:
    """(H, 6) small motions (rotation vector, translation) -> (H, 4, 4) via Rodrigues."""
    w, v = delta[:, :3], delta[:, 3:]
    theta = np.linalg.norm(w, axis=1)[:, None, None]
    W = _skew(w)
    safe = np.where(theta > 1e-12, theta, 1.0)
    a = np.where(theta > 1e-12, np.sin(safe) / safe, 1.0)
    b = np.where(theta > 1e-12, (1 - np.cos(safe)) / safe**2, 0.5)
    T = np.tile(np.eye(4), (len(delta), 1, 1))
    T[:, :3, :3] += a * W + b * (W @ W)
    T[:, :3, 3] = v
    return T


def transform(T: Mat, points: Mat) -> Mat:
    """(H, 4, 4) x (N, 3) -> (H, N, 3)."""
    return points @ T[:, :3, :3].transpose(0, 2, 1) + T[:, None, :3, 3]


def _solve(A: Mat, b: Mat) -> Mat:
    """Batched damped normal equations: small damping keeps flat-face degeneracies finite."""
    damping = 1e-9 + 1e-6 * np.trace(A, axis1=1, axis2=2)[:, None, None]
    return np.linalg.solve(A + damping * np.eye(6), -b[..., None])[..., 0]


def icp_point_to_plane(
    T: Mat,
    data: Mat,
    model: MeshModel,
    iterations: int,
    max_dist: tuple[float, float] = (0.006, 0.002),
) -> tuple[Mat, Mat]:
    """Data -> mesh point-to-plane ICP for H hypotheses at once.

    Correspondences farther than a threshold (shrinking from max_dist[0] to max_dist[1]) are
    ignored. Returns the refined (H, 4, 4) T_object_base and each hypothesis' truncated cost
    (mean of min(d, max_dist[1])^2 over all points, so unexplained points count).
    """
    T = T.copy()
    for i in range(iterations):
        thresh = np.interp(i, [0, max(iterations - 1, 1)], max_dist)
        x = transform(T, data)
        idx, inside = model.grid.query(x)
        m, n = model.samples[idx], model.normals[idx]
        r = np.einsum("hnj,hnj->hn", x - m, n)
        w = (inside & (np.linalg.norm(x - m, axis=2) < thresh)).astype(float)
        J = np.concatenate([np.cross(x, n), n], axis=2)
        Jw = J * w[..., None]
        A = Jw.transpose(0, 2, 1) @ J
        b = (Jw * r[..., None]).sum(axis=1)
        T = twist_to_matrix(_solve(A, b)) @ T
    x = transform(T, data)
    idx, inside = model.grid.query(x)
    m, n = model.samples[idx], model.normals[idx]
    far = ~inside | (np.linalg.norm(x - m, axis=2) > max_dist[1])
    cost = np.where(far, max_dist[1], np.abs(np.einsum("hnj,hnj->hn", x - m, n))) ** 2
    return T, cost.mean(axis=1)


def facing_camera(
    model: MeshModel, T: Mat, camera_centre: NDArray[np.floating]
) -> NDArray[np.bool_]:
    """Samples whose face looks at the camera (back-face test; exact for convex shapes)."""
    c = T[:3, :3] @ camera_centre + T[:3, 3]
    return np.einsum("nj,nj->n", c - model.samples, model.normals) > 0.0


def refine(
    T: Mat,
    data: Mat,
    model: MeshModel,
    outline: OutlineTarget,
    K: Mat,
    T_cam_base: Mat,
    iterations: int = 15,
    max_dist: tuple[float, float] = (0.003, 0.0015),
    outline_weight: float = 0.5,
    reach_px: float = 12.0,
) -> tuple[Mat, float]:
    """Fine stage for one pose: data -> mesh point-to-plane plus mesh outline -> mask outline.

    Depth alone lets a flat face slide or turn under the cloud (point-to-plane has no grip in
    its plane); the outline term grips exactly there. Samples on the mesh's rendered outline
    are projected and pulled along the mask's signed distance field, each to its own offset
    from its own outline. Both terms are in metres (pixels scaled by depth / focal length).
    Returns T_object_base and the RMS of the data -> mesh inliers (m).
    """
    T = T.copy()
    shape = outline.image_shape
    camera_centre = np.linalg.inv(T_cam_base)[:3, 3]
    for i in range(iterations):
        thresh = np.interp(i, [0, max(iterations - 1, 1)], max_dist)
        x = transform(T[None], data)[0]
        _, idx = model.tree.query(x, workers=1)
        m, n = model.samples[idx], model.normals[idx]
        r1 = np.einsum("nj,nj->n", x - m, n)
        w1 = np.linalg.norm(x - m, axis=1) < thresh
        J1 = np.concatenate([np.cross(x, n), n], axis=1)[w1]
        r1 = r1[w1]

        T_co = T_cam_base @ np.linalg.inv(T)
        R_co = T_co[:3, :3]
        seen = np.flatnonzero(facing_camera(model, T, camera_centre))
        pm = model.samples[seen]
        pc = pm @ R_co.T + T_co[:3, 3]
        uv = pc[:, :2] / pc[:, 2:3] * K[[0, 1], [0, 1]] + K[[0, 1], [2, 2]]
        rendered = model.silhouette.render(T_co, K, shape)
        own = outline.own_offset(rendered, uv)
        band = (own > -2.5) & (own < 0.5)
        value, grad = outline.sample(uv[band])
        r2 = value - own[band]
        keep = np.abs(r2) < reach_px
        pm, pc, r2, grad = pm[band][keep], pc[band][keep], r2[keep], grad[keep]
        z = pc[:, 2]
        fx, fy = K[0, 0], K[1, 1]
        # Chain rule: d r / d(camera point) through the projection, then into the object frame
        # (a_o), where a twist moves the point by [m]x w - v.
        gu, gv = grad[:, 0] * fx / z, grad[:, 1] * fy / z
        a_c = np.column_stack([gu, gv, -(gu * pc[:, 0] + gv * pc[:, 1]) / z])
        a_o = a_c @ R_co
        scale = z / fx  # pixels -> metres at the point's depth
        J2 = np.concatenate([np.cross(a_o, pm), -a_o], axis=1) * scale[:, None]
        r2 = r2 * scale

        w_2 = len(r1) / max(len(r2), 1) * outline_weight
        A = J1.T @ J1 + w_2 * (J2.T @ J2)
        b = J1.T @ r1 + w_2 * (J2.T @ r2)
        T = twist_to_matrix(_solve(A[None], b[None]))[0] @ T
    x = transform(T[None], data)[0]
    d, idx = model.tree.query(x, workers=1)
    r = np.einsum("nj,nj->n", x - model.samples[idx], model.normals[idx])
    inl = d < max_dist[1]
    rms = float(np.sqrt(np.mean(r[inl] ** 2))) if inl.any() else float("inf")
    return T, rms
