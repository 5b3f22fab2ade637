"""What registration needs to know about a mesh, computed once per mesh and cached.

Surface samples with normals (and their k-d tree) for point-to-plane ICP, the resting
orientations on a table (trimesh's stable poses) for the coarse search, and the mesh's
rotational symmetries so that a prior can be matched to whichever symmetric twin is nearest.
"""

from __future__ import annotations

import hashlib
import itertools
import threading
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.spatial import cKDTree

Mat = NDArray[np.float64]


@dataclass(frozen=True)
class MeshModel:
    samples: Mat  # (N, 3) surface points, object frame, m
    normals: Mat  # (N, 3) outward unit normals
    tree: cKDTree  # over `samples`
    triangles: Mat  # (F, 3, 3) for silhouettes
    face_normals: Mat  # (F, 3)
    rest_rotations: list[Mat]  # 3x3: object frame -> upright on a horizontal table
    symmetries: list[Mat]  # 4x4 T with mesh(T x) == mesh(x); identity first
    diameter: float  # largest bounding-box diagonal, m


def _sample(mesh: trimesh.Trimesh, count: int, seed: int) -> tuple[Mat, Mat]:
    points, faces = trimesh.sample.sample_surface_even(mesh, count, seed=seed)
    return np.asarray(points), np.asarray(mesh.face_normals[faces])


def _cube_rotations() -> list[Mat]:
    """The 24 proper rotations that permute and flip coordinate axes."""
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            R = np.zeros((3, 3))
            R[range(3), perm] = signs
            if np.linalg.det(R) > 0:
                out.append(R)
    return out


def find_symmetries(mesh: trimesh.Trimesh, tol_ratio: float = 2.0) -> list[Mat]:
    """Rotations about the centre of mass that map the mesh onto itself: an independent sample
    set must land as close to the surface as it does unmoved. Candidates are the axis flips and
    quarter turns in the mesh's own axes and in its principal axes of inertia."""
    dense, _ = _sample(mesh, 20000, seed=1)
    probe, _ = _sample(mesh, 3000, seed=2)
    tree = cKDTree(dense)
    base = float(tree.query(probe)[0].mean())
    centre = np.asarray(mesh.center_mass if mesh.is_volume else mesh.centroid)
    bases = [np.eye(3), np.asarray(mesh.principal_inertia_vectors).T]
    found = [np.eye(4)]
    for axes, Rp in itertools.product(bases, _cube_rotations()):
        R = axes @ Rp @ axes.T
        if any(np.allclose(R, T[:3, :3], atol=1e-6) for T in found):
            continue
        mapped = (probe - centre) @ R.T + centre
        d = tree.query(mapped)[0]
        if d.mean() < tol_ratio * base and np.percentile(d, 99) < 6 * tol_ratio * base:
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R, centre - R @ centre
            found.append(T)
    return found


def build_mesh_model(mesh: trimesh.Trimesh, samples: int = 6000) -> MeshModel:
    points, normals = _sample(mesh, samples, seed=0)
    tree = cKDTree(points)
    rests, probs = trimesh.poses.compute_stable_poses(mesh)
    rest_rotations = [np.asarray(T)[:3, :3] for T, p in zip(rests, probs, strict=True) if p > 0.01]
    return MeshModel(
        samples=points,
        normals=normals,
        tree=tree,
        triangles=np.asarray(mesh.triangles),
        face_normals=np.asarray(mesh.face_normals),
        rest_rotations=rest_rotations or [np.eye(3)],
        symmetries=find_symmetries(mesh),
        diameter=float(np.linalg.norm(mesh.extents)),
    )


def mesh_key(mesh: trimesh.Trimesh) -> str:
    h = hashlib.sha1(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    return h.hexdigest()


class MeshModelCache:
    """Thread-safe LRU of MeshModels by mesh content (the service gets a new object per call)."""

    def __init__(self, size: int = 16) -> None:
        self._size = size
        self._items: OrderedDict[str, MeshModel] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, mesh: trimesh.Trimesh) -> MeshModel:
        key = mesh_key(mesh)
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)
                return self._items[key]
        model = build_mesh_model(mesh)
        with self._lock:
            self._items[key] = model
            while len(self._items) > self._size:
                self._items.popitem(last=False)
        return model
