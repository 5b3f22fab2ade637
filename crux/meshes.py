"""Is a task's mesh file a mesh? A cheap structural check, for `crux validate`.

The perception adapters load object meshes with trimesh and the sim with MuJoCo; both read
STL, OBJ and PLY by extension. Loading a mesh fully costs time and memory that validation
should not spend (and trimesh would import at every `crux validate`), so each format's
structure is checked instead: a binary STL's size is 84 bytes plus 50 per triangle, an ASCII
STL has facets, a PLY has its magic line, a format and a vertex count before `end_header`,
an OBJ is text with vertices and faces; the vertices of an STL and an OBJ are finite numbers
and an OBJ's faces name vertices it has (a NaN vertex or a dangling index loads, then breaks
perception or the sim's collision geometry). Reasons never quote the file's content.
"""

from __future__ import annotations

import re
import struct
from pathlib import Path

import numpy as np

MESH_SUFFIXES = (".stl", ".obj", ".ply")
MAX_MESH_BYTES = 64 << 20  # the shipped meshes are < 1 MB; perception decimates anyway
PLY_VERTICES = re.compile(rb"^element vertex (\d+)\s*$", re.M)
OBJ_VERTEX = re.compile(rb"^v\s+\S+\s+\S+\s+\S+", re.M)
OBJ_FACE = re.compile(rb"^f\s+\S+\s+\S+\s+\S+", re.M)
OBJ_VERTEX_LINE = re.compile(rb"^v\s+(.*)$", re.M)
OBJ_FACE_LINE = re.compile(rb"^f\s+(.*)$", re.M)
STL_VERTEX = re.compile(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)")
# a binary STL triangle: normal, three vertices (float32 each), attribute bytes
STL_TRIANGLE = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])


def mesh_problem(path: Path) -> str:
    """Why `path` (an existing regular file) is not a loadable mesh, or "" when it is."""
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        return f"'{path.name}' is not a mesh file (expected {', '.join(MESH_SUFFIXES)})"
    size = path.stat().st_size
    if size == 0:
        return f"'{path.name}' is empty"
    if size > MAX_MESH_BYTES:
        return f"'{path.name}' is {size} bytes, more than the {MAX_MESH_BYTES} a task mesh may be"
    data = path.read_bytes()
    check = {".stl": _stl, ".obj": _obj, ".ply": _ply}[suffix]
    why = check(data)
    return f"'{path.name}' is not a valid {suffix[1:].upper()} mesh: {why}" if why else ""


def _stl(data: bytes) -> str:
    if len(data) >= 84:
        (count,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * count:
            if count == 0:
                return "it has no triangles"
            triangles = np.frombuffer(data, STL_TRIANGLE, count, offset=84)
            return "" if np.isfinite(triangles["vertices"]).all() else _NOT_FINITE
    if data.lstrip()[:5].lower() == b"solid":
        facets = data.count(b"facet normal")
        if not facets or data.count(b"vertex") < 3 * facets:
            return "an ASCII STL without complete facets"
        return "" if _finite(STL_VERTEX.findall(data)) else _NOT_FINITE
    return "neither binary (84 bytes + 50 per triangle) nor ASCII ('solid ... facet ...')"


def _ply(data: bytes) -> str:
    if not (data.startswith(b"ply\n") or data.startswith(b"ply\r\n")):
        return "it does not start with the 'ply' line"
    end = data.find(b"end_header")
    if end < 0:
        return "no 'end_header'"
    header = data[:end]
    if b"\nformat " not in header:
        return "no 'format' line in its header"
    vertices = PLY_VERTICES.search(header)
    if vertices is None or int(vertices.group(1)) == 0:
        return "no vertices in its header"
    return ""


def _obj(data: bytes) -> str:
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return "an OBJ is text, this file is binary"
    if len(OBJ_VERTEX.findall(data)) < 3:
        return "fewer than 3 vertex ('v x y z') lines"
    if OBJ_FACE.search(data) is None:
        return "no face ('f a b c') lines"
    vertices = [line.split()[:3] for line in OBJ_VERTEX_LINE.findall(data)]
    if not _finite(vertices):
        return _NOT_FINITE
    count = len(vertices)
    for line in OBJ_FACE_LINE.findall(data):
        for corner in line.split():
            try:
                k = int(corner.split(b"/")[0])
            except ValueError:
                return "a face corner that is not a vertex index"
            if not (1 <= k <= count or -count <= k <= -1):
                return f"a face names vertex {k}, the file has {count}"
    return ""


_NOT_FINITE = "a vertex coordinate that is not a finite number"


def _finite(rows: list[tuple[bytes, ...]] | list[list[bytes]]) -> bool:
    """Every coordinate parses as a finite float."""
    try:
        return all(np.isfinite(float(c)) for row in rows for c in row)
    except ValueError:
        return False
