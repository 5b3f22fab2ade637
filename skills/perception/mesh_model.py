"""What registration needs to know about a mesh, computed once per mesh and cached.

Surface samples with normals (and their k-d tree) for point-to-plane ICP, the resting
orientations on a table (trimesh's stable poses) for the coarse search, and the mesh's
rotational symmetries so that a prior can be matched to whichever symmetric twin is nearest.
"""

from __future__ import annotations

import hashlib
import itertools
import logging
import threading
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import trimesh
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from skills.perception.silhouette import SilhouetteShape

Mat = NDArray[np.float64]


@dataclass(frozen=True)
class NearestGrid:
    """The nearest surface sample for every voxel of the mesh's padded bounding box.

    A lookup is an index computation instead of a k-d tree query: the coarse search asks for
    hundreds of thousands of neighbours, and at 0.5 mm a voxel's nearest sample lies on the
    same face as the point's own nearest, so point-to-plane residuals barely change.
    """

    origin: Mat  # (3,) corner of voxel (0, 0, 0)
    voxel: float
    shape: tuple[int, int, int]
    nearest: NDArray[np.int32]  # (X * Y * Z,) sample index per voxel

    @staticmethod
    def build(points: Mat, tree: cKDTree, voxel: float = 0.0005, pad: float = 0.008) -> NearestGrid:
        lo = points.min(axis=0) - pad
        nx, ny, nz = (int(n) for n in np.ceil((points.max(axis=0) + pad - lo) / voxel))
        shape = (nx, ny, nz)
        axes = [lo[k] + voxel * (np.arange(shape[k]) + 0.5) for k in range(3)]
        centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        nearest = tree.query(centres, workers=1)[1].astype(np.int32)
        return NearestGrid(origin=lo, voxel=voxel, shape=shape, nearest=nearest)

    def query(self, x: Mat) -> tuple[NDArray[np.int32], NDArray[np.bool_]]:
        """Nearest sample index per point, and whether the point lies inside the grid (points
        outside are farther than `pad` from the mesh: give them no correspondence)."""
        ijk = np.floor((x - self.origin) / self.voxel).astype(np.int64)
        inside = np.all((ijk >= 0) & (ijk < self.shape), axis=-1)
        ijk = np.clip(ijk, 0, np.array(self.shape) - 1)
        flat = (ijk[..., 0] * self.shape[1] + ijk[..., 1]) * self.shape[2] + ijk[..., 2]
        return self.nearest[flat], inside


@dataclass(frozen=True)
class MeshModel:
    samples: Mat  # (N, 3) surface points, object frame, m
    normals: Mat  # (N, 3) outward unit normals
    tree: cKDTree  # over `samples`
    silhouette: SilhouetteShape
    hull: Mat  # (V, 3) convex hull vertices: the lowest point of the mesh at a pose
    grid: NearestGrid  # nearest sample by voxel, for the coarse search
    rest_rotations: list[Mat]  # 3x3: object frame -> upright on a horizontal table
    symmetries: list[Mat]  # 4x4 T with mesh(T x) == mesh(x); identity first
    diameter: float  # largest bounding-box diagonal, m


# sample_surface_even drops points closer than its spacing and warns when that leaves fewer
# than asked (every trial, on every box mesh); fewer, evenly spread, is what we want.
logging.getLogger("trimesh.sample").setLevel(logging.ERROR)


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


_SYMMETRIES: OrderedDict[str, list[Mat]] = OrderedDict()
_SYMMETRIES_LOCK = threading.Lock()
SYMMETRY_CACHE_SIZE = 64


def mesh_symmetries(mesh: trimesh.Trimesh) -> list[Mat]:
    """`find_symmetries`, computed once per mesh content in a process: `Detect` asks at every
    start (~0.5 s each, ~1.4 s of a Lego trial) and the answer depends on the mesh only (its
    samples are seeded). The matrices are shared: read-only."""
    key = mesh_key(mesh)
    with _SYMMETRIES_LOCK:
        found = _SYMMETRIES.get(key)
        if found is not None:
            _SYMMETRIES.move_to_end(key)
            return list(found)
    found = find_symmetries(mesh)
    for T in found:
        T.setflags(write=False)
    with _SYMMETRIES_LOCK:
        _SYMMETRIES[key] = found
        while len(_SYMMETRIES) > SYMMETRY_CACHE_SIZE:
            _SYMMETRIES.popitem(last=False)
    return list(found)


def build_mesh_model(mesh: trimesh.Trimesh, samples: int = 6000) -> MeshModel:
    points, normals = _sample(mesh, samples, seed=0)
    tree = cKDTree(points)
    rests, probs = trimesh.poses.compute_stable_poses(mesh)
    rest_rotations = [np.asarray(T)[:3, :3] for T, p in zip(rests, probs, strict=True) if p > 0.01]
    return MeshModel(
        samples=points,
        normals=normals,
        tree=tree,
        grid=NearestGrid.build(points, tree),
        silhouette=SilhouetteShape.from_mesh(mesh),
        hull=np.asarray(mesh.convex_hull.vertices),
        rest_rotations=rest_rotations or [np.eye(3)],
        symmetries=mesh_symmetries(mesh),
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
