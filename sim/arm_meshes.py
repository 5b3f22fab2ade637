"""The Panda's link and hand meshes on the cell's FR3, from the installed example-robot-data.

`sim/assets/fr3.xml` stays the model of record: kinematics, inertias, limits, the finger and pad
boxes the grasps were tuned on, and what pinocchio loads. `dress(spec)` only swaps shapes, in
the same body frames (franka_description's link frames are fr3.xml's DH frames; the FR3 shares
the Panda's kinematics):

- links 0-7 and the hand collide through the package's collision .stl (MuJoCo collides their
  convex hulls) with the capsules' contact classes and parameters (the table and the parts),
  and with each other through a bit of their own (`SELF`; MuJoCo leaves parent-child pairs
  out), as the real arm would: the capsules passed through each other. In lego_stack's scripted
  routine no two links come within 2 cm. The .stl geoms are in group 3 (hidden).
- they look like the visual .dae meshes, read with trimesh (through pycollada), merged per link
  and colour and decimated (`VISUAL_KEEP`): contype 0, group 2. That takes ~1.5 s in every
  process that builds a cell (each eval worker, each CLI call), so the result is kept on disk
  (`cache_folder`) and later processes read ~1 MB of STL instead (0.15 s).
- the fingers keep fr3.xml's boxes, in contact and in look: the grasps were tuned on their
  contacts, and the wrist camera sees them: the shipped policies were trained on that image.
  With finger.dae drawn instead, every crop the learned insert sees changed (7-16 % of its
  pixels, `bench/wrist_meshes.py`); with the boxes, no crop changes by a bit.

Without the `sim` extra (example-robot-data, pycollada, fast-simplification) the arm keeps
fr3.xml's capsules and `dress` says so once per process on stderr: a lean install still runs
every task, with the same contacts at the fingers, and nothing is downloaded at run time.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import sys
import tempfile
import zipfile
from collections import defaultdict
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import trimesh
from numpy.typing import NDArray
from trimesh.visual import TextureVisuals

DISTRIBUTION = "example-robot-data"
OPTIONAL_MODULES = ("collada", "fast_simplification")  # trimesh's .dae reader, the decimation
MESHES = "robots/panda_description/meshes"
LINKS = tuple(f"link{i}" for i in range(8))
HIDDEN = 3  # MuJoCo's default visualisation hides geom group 3
SELF = 4  # contact bit the link meshes share (no scene uses it): links collide with each other
VISIBLE = 2  # the group fr3.xml gives the robot's geoms
# The .dae meshes have 134k triangles; rendered on the CPU they tripled a wrist frame's cost
# (2.6 -> 14-17 ms) and quadrupled the overview's. Quadric decimation to 15 % of the faces
# (20k) looks the same at the cameras' resolutions and costs ~1-2 ms more than the capsules.
VISUAL_KEEP = 0.15
MIN_DECIMATED = 200  # faces: smaller parts are kept whole
CACHE_FORMAT = 1  # bump when VisualPart or what _convert computes changes (`cache_folder`)
_CONTACT_FIELDS = ("contype", "conaffinity", "condim", "friction", "solref", "solimp", "priority")


@dataclass(frozen=True)
class VisualPart:
    """One colour of one visual mesh, in its body's frame, as a binary STL for MuJoCo."""

    stl: bytes
    rgba: tuple[float, float, float, float]


def binary_stl(vertices: NDArray[np.float64], faces: NDArray[np.int64]) -> bytes:
    """Triangles as binary STL (normals left 0: MuJoCo computes its own)."""
    record = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
    triangles = np.zeros(len(faces), dtype=record)
    triangles["corners"] = vertices[faces]
    return bytes(80) + np.uint32(len(faces)).tobytes() + triangles.tobytes()


@cache
def mesh_dir() -> Path | None:
    """The installed Panda mesh folder, or None (with one line on stderr) without the extra."""
    missing = [m for m in OPTIONAL_MODULES if importlib.util.find_spec(m) is None]
    try:
        dist = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        missing.insert(0, DISTRIBUTION)
        dist = None
    folder = None
    if dist is not None:
        marker = f"{MESHES}/collision/link0.stl"
        hit = next((f for f in dist.files or () if str(f).endswith(marker)), None)
        folder = Path(str(dist.locate_file(hit))).parents[1] if hit is not None else None
        if folder is None:
            missing.append(f"{marker} in {DISTRIBUTION}")
    if missing:
        print(
            f"sim: {', '.join(missing)} not installed: the simulated arm is drawn and collides "
            "as fr3.xml's capsules (pip install 'crux[sim]' for the Panda's meshes)",
            file=sys.stderr,
        )
        return None
    return folder


def cache_folder() -> Path:
    """Where the decimated visual meshes are kept: one folder per example-robot-data version
    and decimation (`$XDG_CACHE_HOME/crux`, else `~/.cache/crux`); a change of either makes a
    new folder, so no stale entry is ever read."""
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "crux"
    version = importlib.metadata.version(DISTRIBUTION)
    return root / f"arm_meshes-{version}-keep{VISUAL_KEEP}-min{MIN_DECIMATED}-v{CACHE_FORMAT}"


@cache
def visual_parts(name: str) -> tuple[VisualPart, ...]:
    """`visual/NAME.dae` as one mesh per colour: from the disk cache when it holds it, else
    converted and written there (atomically: a crash or a racing process leaves no partial
    file; an unwritable cache only costs the conversion). Once per process."""
    file = cache_folder() / f"{name}.npz"
    try:
        with np.load(file, allow_pickle=False) as saved:
            count = len(saved["rgba"])
            return tuple(
                VisualPart(saved[f"stl{i}"].tobytes(), _rgba(saved["rgba"][i]))
                for i in range(count)
            )
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):  # absent or damaged: convert
        pass
    parts = _convert(name)
    arrays: dict[str, Any] = {
        f"stl{i}": np.frombuffer(part.stl, np.uint8) for i, part in enumerate(parts)
    }
    arrays["rgba"] = np.array([p.rgba for p in parts])
    tmp = None
    try:
        file.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=file.parent, suffix=".tmp", delete=False) as out:
            tmp = Path(out.name)
            np.savez(out, **arrays)
        os.replace(tmp, file)
    except OSError as exc:
        print(f"sim: could not keep the arm meshes in {file.parent}: {exc}", file=sys.stderr)
        if tmp is not None:
            tmp.unlink(missing_ok=True)
    return parts


def _rgba(row: NDArray[np.float64]) -> tuple[float, float, float, float]:
    r, g, b, a = (float(c) for c in row)
    return r, g, b, a


def _convert(name: str) -> tuple[VisualPart, ...]:
    """Read, merge per colour and decimate one .dae (the module docstring's ~1.5 s)."""
    import fast_simplification  # the sim extra's: imported only where mesh_dir() found it

    folder = mesh_dir()
    assert folder is not None
    scene = trimesh.load_scene(folder / "visual" / f"{name}.dae")
    by_colour: dict[tuple[int, ...], list[trimesh.Trimesh]] = defaultdict(list)
    for mesh in scene.dump():
        visual = getattr(mesh, "visual", None)
        if not isinstance(mesh, trimesh.Trimesh) or visual is None:
            raise ValueError(f"{name}.dae: {type(mesh).__name__} is not a coloured triangle mesh")
        source = visual.material if isinstance(visual, TextureVisuals) else visual
        by_colour[tuple(int(c) for c in source.main_color)].append(mesh)
    parts = []
    for (r, g, b, a), meshes in sorted(by_colour.items()):
        corners = np.vstack([m.vertices[m.faces] for m in meshes]).reshape(-1, 3)
        # the .dae repeats a vertex per face; the decimation needs them shared (process=True)
        merged = trimesh.Trimesh(corners, np.arange(len(corners)).reshape(-1, 3), process=True)
        vertices, faces = np.asarray(merged.vertices), np.asarray(merged.faces)
        if len(faces) > MIN_DECIMATED:
            vertices, faces = fast_simplification.simplify(
                vertices.astype(np.float32), faces.astype(np.int32), 1.0 - VISUAL_KEEP
            )
        parts.append(VisualPart(binary_stl(vertices, faces), (r / 255, g / 255, b / 255, a / 255)))
    return tuple(parts)


def _add_visual(spec: mujoco.MjSpec, body: mujoco.MjsBody, name: str) -> None:
    for i, part in enumerate(visual_parts(name)):
        mesh = f"{body.name}_visual{i}"
        # an in-memory asset (MuJoCo's mesh cache keeps it decoded between compiles)
        spec.assets = {**spec.assets, f"{mesh}.stl": part.stl}
        spec.add_mesh(
            name=mesh,
            file=f"{mesh}.stl",
            inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL,  # open surfaces: no volume
        )
        body.add_geom(
            name=mesh,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=mesh,
            contype=0,
            conaffinity=0,
            group=VISIBLE,
            rgba=list(part.rgba),
            mass=0.0,
        )


def dress(spec: mujoco.MjSpec) -> bool:
    """Give `spec`'s FR3 the Panda's meshes (module docstring); False: it keeps the capsules."""
    folder = mesh_dir()
    if folder is None:
        return False
    for name in (*LINKS, "hand"):
        body = spec.body(name)
        shapes = [g for g in body.geoms if g.type != mujoco.mjtGeom.mjGEOM_MESH]
        if not shapes:
            raise ValueError(f"{name}: no primitive geom in fr3.xml to take contact classes from")
        mesh = f"{name}_collision"
        spec.add_mesh(name=mesh, file=str(folder / "collision" / f"{name}.stl"))
        collision = body.add_geom(
            name=mesh, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh, group=HIDDEN, mass=0.0
        )
        for field in _CONTACT_FIELDS:
            setattr(collision, field, getattr(shapes[0], field))
        collision.contype |= SELF
        collision.conaffinity |= SELF
        for geom in shapes:
            spec.delete(geom)
        _add_visual(spec, body, name)
    return True
