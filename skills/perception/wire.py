"""JSON wire format of the perception service, shared by server and client.

Images travel as base64 PNG (lossless, small for masks), float arrays (depth, mesh
vertices) as base64 .npy loaded with allow_pickle=False, poses as {"p": [3], "q": [4]}.
Anything malformed raises `WireError`, which the server answers with HTTP 400; an image or
array over the size bounds raises `WireTooLarge` (HTTP 413). The bounds are checked from the
PNG and .npy headers, before anything is decoded or allocated: a 250 kB PNG can inflate to
8000 x 8000 pixels, and a .npy header can declare 2^40 floats.
"""

from __future__ import annotations

import base64
import binascii
import io
import math
import struct
from typing import Any, cast

import cv2
import numpy as np
import trimesh
from numpy.typing import NDArray

from skills.perception.types import Mask, PoseEstimate
from skills.robot import Pose, RGBDFrame

# 4096 x 4096: a 4K frame fits, with room; a colour image at the cap decodes to 48 MiB.
MAX_IMAGE_PIXELS = 4096 * 4096
MAX_ARRAY_ELEMENTS = MAX_IMAGE_PIXELS  # a depth map at the image cap, or 5.6 M mesh vertices
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
TOKEN_ENV = "CRUX_PERCEPTION_TOKEN"  # the service's bearer token, for server and client


class WireError(ValueError):
    """A request or response that does not follow the wire format."""


class WireTooLarge(WireError):
    """An image or array larger than the bounds above (HTTP 413, not 400)."""


def _b64decode(text: Any, what: str) -> bytes:
    if not isinstance(text, str):
        raise WireError(f"{what}: expected a base64 string, got {type(text).__name__}")
    try:
        return base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError) as e:
        raise WireError(f"{what}: not valid base64 ({e})") from e


def encode_png(image: NDArray) -> str:
    """uint8 (H, W, 3) RGB or bool/uint8 (H, W) -> base64 PNG."""
    if image.dtype == bool:
        image = image.astype(np.uint8) * 255
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise WireError("PNG encoding failed")
    return base64.b64encode(buf.tobytes()).decode("ascii")


def _png_size(data: bytes, what: str) -> tuple[int, int]:
    """(width, height) from the PNG's IHDR chunk, which the PNG spec puts first at a fixed
    offset. Read by hand: OpenCV has no header-only read, and Pillow's lazy open warns or
    raises through a process-wide decompression-bomb setting."""
    if len(data) < 24 or data[:8] != _PNG_SIGNATURE or data[12:16] != b"IHDR":
        raise WireError(f"{what}: not a PNG image")
    width, height = struct.unpack(">II", data[16:24])
    return width, height


def decode_png(
    text: Any, what: str, colour: bool, max_pixels: int = MAX_IMAGE_PIXELS
) -> NDArray[np.uint8]:
    """A PNG no larger than `max_pixels`, checked from its header before decoding."""
    data = _b64decode(text, what)
    width, height = _png_size(data, what)
    if width * height > max_pixels:
        raise WireTooLarge(
            f"{what}: a {width} x {height} image is over the {max_pixels} pixel limit"
        )
    flag = cv2.IMREAD_COLOR if colour else cv2.IMREAD_GRAYSCALE
    image = cv2.imdecode(np.frombuffer(data, np.uint8), flag)
    if image is None:
        raise WireError(f"{what}: not a PNG image")
    out = cv2.cvtColor(image, cv2.COLOR_BGR2RGB) if colour else image
    return cast(NDArray[np.uint8], out)  # cv2's stubs drop the dtype


def encode_npy(array: NDArray) -> str:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(array), allow_pickle=False)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _npy_header(data: bytes, what: str) -> tuple[tuple[int, ...], np.dtype, int]:
    """(shape, dtype, offset of the data) from a .npy header, via numpy's own reader."""
    fp = io.BytesIO(data)
    try:
        version = np.lib.format.read_magic(fp)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(fp)
        elif version == (2, 0):
            shape, _, dtype = np.lib.format.read_array_header_2_0(fp)
        else:
            raise ValueError(f".npy version {version} is not supported")
    except (ValueError, OSError, EOFError, SyntaxError) as e:
        raise WireError(f"{what}: not a .npy array ({e})") from e
    return shape, dtype, fp.tell()


def decode_npy(text: Any, what: str, max_elements: int = MAX_ARRAY_ELEMENTS) -> NDArray:
    """A numeric array of at most `max_elements` whose header's shape and dtype match the
    bytes that follow it, checked before numpy allocates anything."""
    data = _b64decode(text, what)
    shape, dtype, offset = _npy_header(data, what)
    if dtype.kind not in "biuf":
        raise WireError(f"{what}: numeric array expected, got dtype {dtype}")
    count = math.prod(shape)
    if count > max_elements:
        raise WireTooLarge(f"{what}: shape {shape} is over the {max_elements} element limit")
    if count * dtype.itemsize != len(data) - offset:
        raise WireError(
            f"{what}: header declares {shape} {dtype} ({count * dtype.itemsize} bytes), "
            f"{len(data) - offset} bytes follow"
        )
    try:
        return np.load(io.BytesIO(data), allow_pickle=False)
    except (ValueError, OSError, EOFError) as e:
        raise WireError(f"{what}: not a .npy array ({e})") from e


def _field(obj: Any, key: str, where: str) -> Any:
    if not isinstance(obj, dict):
        raise WireError(f"{where}: expected an object, got {type(obj).__name__}")
    if key not in obj:
        raise WireError(f"{where}: missing field {key!r}")
    return obj[key]


def _floats(value: Any, shape: tuple[int, ...], what: str) -> NDArray[np.float64]:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise WireError(f"{what}: numbers expected ({e})") from e
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise WireError(f"{what}: expected finite numbers of shape {shape}, got {array.shape}")
    return array


def pose_to_json(pose: Pose) -> dict[str, list[float]]:
    return {"p": pose.p.tolist(), "q": pose.q.tolist()}


def pose_from_json(obj: Any, where: str = "pose") -> Pose:
    p = _floats(_field(obj, "p", where), (3,), f"{where}.p")
    q = _floats(_field(obj, "q", where), (4,), f"{where}.q")
    try:
        return Pose(p, q)
    except ValueError as e:
        raise WireError(f"{where}: {e}") from e


def frame_to_json(frame: RGBDFrame) -> dict[str, Any]:
    return {
        "rgb": encode_png(frame.rgb),
        "depth": encode_npy(frame.depth.astype(np.float32)),
        "K": np.asarray(frame.K).tolist(),
        "camera_pose": pose_to_json(frame.camera_pose),
        "time": float(frame.time),
    }


def frame_from_json(obj: Any, where: str = "frame") -> RGBDFrame:
    rgb = decode_png(_field(obj, "rgb", where), f"{where}.rgb", colour=True)
    depth = decode_npy(_field(obj, "depth", where), f"{where}.depth").astype(np.float32)
    if depth.shape != rgb.shape[:2]:
        raise WireError(f"{where}: depth {depth.shape} does not match rgb {rgb.shape[:2]}")
    return RGBDFrame(
        rgb=rgb,
        depth=depth,
        K=_floats(_field(obj, "K", where), (3, 3), f"{where}.K"),
        camera_pose=pose_from_json(_field(obj, "camera_pose", where), f"{where}.camera_pose"),
        time=float(_floats(obj.get("time", 0.0), (), f"{where}.time")),
    )


def mask_to_json(mask: Mask) -> dict[str, Any]:
    return {
        "mask": encode_png(mask.mask),
        "score": float(mask.score),
        "bbox": [int(v) for v in mask.bbox],
        "label": str(mask.label),
    }


def mask_from_json(obj: Any, where: str = "mask") -> Mask:
    pixels = decode_png(_field(obj, "mask", where), f"{where}.mask", colour=False) > 0
    bbox = _floats(_field(obj, "bbox", where), (4,), f"{where}.bbox").astype(int)
    score = float(_floats(_field(obj, "score", where), (), f"{where}.score"))
    return Mask(mask=pixels, score=score, bbox=tuple(bbox), label=str(obj.get("label", "")))


def mesh_to_json(mesh: trimesh.Trimesh) -> dict[str, str]:
    return {
        "vertices": encode_npy(np.asarray(mesh.vertices, dtype=np.float64)),
        "faces": encode_npy(np.asarray(mesh.faces, dtype=np.int64)),
    }


def mesh_from_json(obj: Any, where: str = "mesh") -> trimesh.Trimesh:
    vertices = decode_npy(_field(obj, "vertices", where), f"{where}.vertices")
    faces = decode_npy(_field(obj, "faces", where), f"{where}.faces")
    if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise WireError(f"{where}: vertices and faces must be (N, 3) and (F, 3)")
    if faces.size == 0 or faces.min() < 0 or faces.max() >= len(vertices):
        raise WireError(f"{where}: faces index vertices that do not exist")
    return trimesh.Trimesh(vertices=vertices, faces=faces, process=False)


def estimate_to_json(est: PoseEstimate) -> dict[str, Any]:
    return {
        "pose": pose_to_json(est.pose),
        "score": float(est.score),
        "iou": float(est.iou),
        "residual": float(est.residual) if np.isfinite(est.residual) else None,
        "elapsed": float(est.elapsed),
        "accepted": bool(est.accepted),
        "reason": str(est.reason),
    }


def estimate_from_json(obj: Any) -> PoseEstimate:
    residual = _field(obj, "residual", "estimate")
    return PoseEstimate(
        pose=pose_from_json(_field(obj, "pose", "estimate"), "estimate.pose"),
        score=float(_field(obj, "score", "estimate")),
        iou=float(_field(obj, "iou", "estimate")),
        residual=float("inf") if residual is None else float(residual),
        elapsed=float(_field(obj, "elapsed", "estimate")),
        accepted=bool(_field(obj, "accepted", "estimate")),
        reason=str(obj.get("reason", "")),
    )
