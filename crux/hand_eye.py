"""Hand-eye calibration of the wrist camera (`crux calibrate hand-eye`): where the camera sits
on the flange, from views of a fixed ChArUco board.

Each view is a wrist image and the flange's pose in the base frame. OpenCV's CharucoDetector
finds the board's corners, solvePnP gives the board in the camera frame, and calibrateHandEye
(eye-in-hand, Park's method) solves AX = XB over the pairs of views for the camera's pose in
the flange frame; a least-squares fit of every corner's reprojection (the extrinsic and the
board's place) refines it. The result is written into the cell file's `camera.hand_eye` by replacing
the two values' text in place: comments, order and every other byte of the file are kept,
and the file is re-read (validated) before it replaces the old one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import cv2
import numpy as np
import yaml
from numpy.typing import NDArray
from pydantic import Field, ValidationError
from scipy.optimize import least_squares

from crux.cell_file import load_cell
from crux.problems import Problems, TreeInvalid
from crux.yaml_source import compose_file, find, locate, to_python
from skills.robot import Pose
from skills.user_model import Quaternion, UserModel

MIN_VIEWS = 5  # calibrateHandEye needs 3; rotations about several axes need more
MIN_CORNERS = 6  # ChArUco corners for a view's board pose
CLOSED_FORMS = (cv2.CALIB_HAND_EYE_PARK, cv2.CALIB_HAND_EYE_TSAI, cv2.CALIB_HAND_EYE_HORAUD)
MAX_REPROJECTION_PX = 1.0  # RMS; above it a view's corners or pose are wrong: left out


@dataclass(frozen=True)
class Board:
    """A ChArUco board: squares across and down, square and marker sides in m, dictionary."""

    squares: tuple[int, int] = (7, 5)
    square: float = 0.03
    marker: float = 0.022
    dictionary: int = cv2.aruco.DICT_4X4_50

    def make(self) -> cv2.aruco.CharucoBoard:
        words = cv2.aruco.getPredefinedDictionary(self.dictionary)
        return cv2.aruco.CharucoBoard(self.squares, self.square, self.marker, words)

    @property
    def size(self) -> tuple[float, float]:
        """Width and height of the board in m."""
        return self.squares[0] * self.square, self.squares[1] * self.square

    def image(self, pixels_per_m: float = 5000.0) -> NDArray:
        """The board's printable image (grey), `pixels_per_m` across its exact size."""
        w, h = (round(s * pixels_per_m) for s in self.size)
        return self.make().generateImage((w, h), marginSize=0, borderBits=1)


@dataclass(frozen=True)
class HandEye:
    """The camera's optical frame in the flange frame, and how well the views agree."""

    camera: Pose
    views: int  # views whose board was found
    spread_mm: float  # RMS of the board's position in the base frame over the views
    spread_deg: float  # RMS of its orientation's angle from their mean


@dataclass(frozen=True)
class _Seen:
    """One view's board: its pose in the camera frame and the corners it rests on."""

    pose: Pose
    objects: NDArray  # N x 3, board frame
    pixels: NDArray  # N x 2


def board_in_camera(rgb: NDArray, K: NDArray, dist: NDArray, board: Board) -> Pose | None:
    """The board's pose in the camera frame from one image; None when too few corners show."""
    seen = _see(rgb, K, dist, board)
    return None if seen is None else seen.pose


def _see(rgb: NDArray, K: NDArray, dist: NDArray, board: Board) -> _Seen | None:
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    detector = cv2.aruco.CharucoDetector(board.make())
    corners, ids, _, _ = detector.detectBoard(grey)
    if ids is None or len(ids) < MIN_CORNERS:
        return None
    # ChArUco corners as one array (the stubs know only the markers' list form)
    objects, pixels = board.make().matchImagePoints(corners, ids)  # type: ignore[call-overload]
    ok, rvec, tvec = cv2.solvePnP(objects, pixels, K, dist, flags=cv2.SOLVEPNP_IPPE)  # planar
    if not ok:
        return None
    rvec, tvec = cv2.solvePnPRefineLM(objects, pixels, K, dist, rvec, tvec)
    projected, _ = cv2.projectPoints(objects, rvec, tvec, K, dist)
    residual = projected.reshape(-1, 2) - pixels.reshape(-1, 2)
    rms = float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))
    if not (np.isfinite(rms) and rms <= MAX_REPROJECTION_PX):  # NaN: a degenerate fit
        return None
    R, _ = cv2.Rodrigues(rvec)
    pose = Pose.from_rotation(R, tvec.ravel())
    return _Seen(pose, objects.reshape(-1, 3).astype(float), pixels.reshape(-1, 2).astype(float))


def calibrate(
    images: Sequence[NDArray],
    flanges: Sequence[Pose],
    K: NDArray,
    dist: NDArray | None = None,
    board: Board | None = None,
) -> HandEye:
    """The camera in the flange frame from views (image i taken with the flange at
    `flanges[i]`, base frame) of one board that did not move; ValueError with too few views."""
    board = board or Board()
    dist = np.zeros(5) if dist is None else np.asarray(dist, float)
    pairs = [
        (flange, seen)
        for image, flange in zip(images, flanges, strict=True)
        if (seen := _see(image, K, dist, board)) is not None
    ]
    if len(pairs) < MIN_VIEWS:
        raise ValueError(
            f"the board was found in {len(pairs)} of {len(images)} views: at least {MIN_VIEWS} "
            "are needed, from orientations that differ about several axes"
        )
    args = (
        [f.rotation for f, _ in pairs],
        [np.asarray(f.p) for f, _ in pairs],
        [s.pose.rotation for _, s in pairs],
        [np.asarray(s.pose.p) for _, s in pairs],
    )
    for method in CLOSED_FORMS:  # one that degenerates on these views returns NaN: the next
        R, t = cv2.calibrateHandEye(*args, method=method)
        if np.all(np.isfinite(R)) and np.all(np.isfinite(t)):
            break
    else:
        raise ValueError("the views' orientations are degenerate: turn the wrist about more axes")
    camera = _refine(Pose.from_rotation(R, t.ravel()), pairs, K, dist)
    mm, deg = _spread([_compose(_compose(f, camera), s.pose) for f, s in pairs])
    return HandEye(camera, len(pairs), mm, deg)


def _refine(camera: Pose, pairs: list[tuple[Pose, _Seen]], K: NDArray, dist: NDArray) -> Pose:
    """The extrinsic and the board's pose in the base frame that reproject every view's
    corners best (least squares in pixels), from calibrateHandEye's closed form: the closed
    form weighs each view's pose alike, however few corners or far the board was."""
    board = _compose(_compose(pairs[0][0], camera), pairs[0][1].pose)

    def unpack(x: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray]:
        return cv2.Rodrigues(x[0:3])[0], x[3:6], cv2.Rodrigues(x[6:9])[0], x[9:12]

    def residuals(x: NDArray) -> NDArray:
        Rx, tx, Rb, tb = unpack(x)
        out = []
        for flange, seen in pairs:
            Rc, tc = flange.rotation @ Rx, np.asarray(flange.p) + flange.rotation @ tx
            R, t = Rc.T @ Rb, Rc.T @ (tb - tc)  # the board in the camera frame
            rvec, _ = cv2.Rodrigues(R)
            projected, _ = cv2.projectPoints(seen.objects, rvec, t, K, dist)
            out.append((projected.reshape(-1, 2) - seen.pixels).ravel())
        return np.concatenate(out)

    x0 = np.concatenate(
        [cv2.Rodrigues(camera.rotation)[0].ravel(), camera.p,
         cv2.Rodrigues(board.rotation)[0].ravel(), board.p]
    )  # fmt: skip
    fit = least_squares(residuals, x0, method="lm")
    Rx, tx, _, _ = unpack(fit.x)
    return Pose.from_rotation(Rx, tx)


def _compose(a: Pose, b: Pose) -> Pose:
    ra = a.rotation
    return Pose.from_rotation(ra @ b.rotation, np.asarray(a.p) + ra @ np.asarray(b.p))


def _spread(boards: list[Pose]) -> tuple[float, float]:
    """How far the board's base-frame poses (one per view) lie from their mean: the fit's
    consistency, which a wrong extrinsic spreads."""
    p = np.array([b.p for b in boards])
    mm = float(np.sqrt(((p - p.mean(axis=0)) ** 2).sum(axis=1).mean()) * 1e3)
    mean = boards[0].rotation
    angles = [angle_between(mean, b.rotation) for b in boards]
    return round(mm, 3), round(float(np.sqrt(np.mean(np.square(angles)))), 3)


def angle_between(a: NDArray, b: NDArray) -> float:
    """The angle of the rotation from `a` to `b`, degrees."""
    c = (np.trace(a.T @ b) - 1.0) / 2.0
    return math.degrees(math.acos(float(np.clip(c, -1.0, 1.0))))


def write_hand_eye(path: Path, camera: Pose) -> None:
    """Set `camera.hand_eye` of the cell file at `path` to `camera`, in place: only the text
    of its `position` and `quaternion` values changes; the file must already hold both (the
    template does). TreeInvalid when the file or the result does not validate."""
    problems = Problems()
    if compose_file(path, str(path), problems) is None:  # safe: checked as every file is
        problems.raise_if_any()
    text = path.read_text(encoding="utf-8")
    root = yaml.compose(text, Loader=yaml.SafeLoader)  # the pure loader: marks in characters
    q = np.asarray(camera.q, float)
    values = {
        "position": [round(float(v), 6) for v in camera.p],
        "quaternion": [round(float(v), 7) for v in (q if q[0] >= 0 else -q)],
    }
    spans = []
    for key, value in values.items():
        node = find(root, ("camera", "hand_eye", key))
        if not isinstance(node, yaml.SequenceNode) or node.flow_style is not True:
            problems.at(
                str(path),
                None if node is None else node.start_mark,
                f"camera.hand_eye.{key} must be written as a list in brackets, e.g. [0, 0, 0]",
                hint="cells/fr3_example.yaml has the layout",
            )
            continue
        spans.append((node.start_mark.index, node.end_mark.index, str(value)))
    problems.raise_if_any()
    for start, end, new in sorted(spans, reverse=True):
        text = text[:start] + new + text[end:]
    staged = path.with_name(f".{path.name}.new")
    staged.write_text(text, encoding="utf-8")
    try:
        if load_cell(staged, problems) is None:
            raise TreeInvalid(list(problems))
        staged.replace(path)
    finally:
        staged.unlink(missing_ok=True)


VIEWS_FILE = "views.yaml"


class _Flange(UserModel):
    position: tuple[float, float, float]
    quaternion: Quaternion


class _View(UserModel):
    image: str = Field(pattern=r"^[A-Za-z0-9_.-]+\.png$")  # a file beside views.yaml
    flange: _Flange  # base frame, when the image was taken


class _BoardSpec(UserModel):
    squares: tuple[Annotated[int, Field(ge=3, le=30)], Annotated[int, Field(ge=3, le=30)]] = (7, 5)
    square: float = Field(0.03, gt=0.0, le=0.2)
    marker: float = Field(0.022, gt=0.0, le=0.2)
    dictionary: Literal["DICT_4X4_50", "DICT_5X5_100", "DICT_6X6_250"] = "DICT_4X4_50"


class ViewsFile(UserModel):
    """`views.yaml` of a capture folder: the camera's intrinsics, the board, each view."""

    K: tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
    dist: tuple[float, ...] = Field((0.0, 0.0, 0.0, 0.0, 0.0), max_length=14)
    board: _BoardSpec = Field(default_factory=_BoardSpec)
    views: list[_View] = Field(min_length=MIN_VIEWS, max_length=500)


def write_views(folder: Path, images: Sequence[NDArray], flanges: Sequence[Pose], K: NDArray,
                board: Board) -> Path:  # fmt: skip
    """A capture folder: each image as NNN.png and `views.yaml` (what `read_views` reads)."""
    folder.mkdir(parents=True, exist_ok=True)
    views = []
    for i, (image, flange) in enumerate(zip(images, flanges, strict=True)):
        cv2.imwrite(str(folder / f"{i:03d}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        at = {"position": [float(v) for v in flange.p], "quaternion": [float(v) for v in flange.q]}
        views.append({"image": f"{i:03d}.png", "flange": at})
    name = next(k for k in _DICTIONARIES if getattr(cv2.aruco, k) == board.dictionary)
    doc = {
        "K": np.asarray(K, float).tolist(),
        "board": {
            "squares": list(board.squares),
            "square": board.square,
            "marker": board.marker,
            "dictionary": name,
        },  # fmt: skip
        "views": views,
    }
    path = folder / VIEWS_FILE
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


_DICTIONARIES = ("DICT_4X4_50", "DICT_5X5_100", "DICT_6X6_250")


def read_views(folder: Path) -> tuple[list[NDArray], list[Pose], NDArray, NDArray, Board]:
    """Images, flange poses, K, distortion and board of a capture folder; TreeInvalid with
    every problem (located in views.yaml) otherwise."""
    path = folder / VIEWS_FILE
    shown = str(path)
    problems = Problems()
    if not path.is_file():
        problems.at(shown, None, f"no {VIEWS_FILE} in {folder}", hint="docs/hardware.md")
        problems.raise_if_any()
    root = compose_file(path, shown, problems)
    problems.raise_if_any()
    assert root is not None
    try:
        doc = ViewsFile.model_validate(to_python(root, lambda s: s.value))
    except ValidationError as err:
        for e in err.errors(include_url=False):
            loc = tuple(e["loc"])
            where = ".".join(str(p) for p in loc)
            problems.at(shown, locate(root, loc), f"'{where}': {e['msg']}")
        problems.raise_if_any()
        raise AssertionError("unreachable") from None
    images = []
    for i, view in enumerate(doc.views):
        image = cv2.imread(str(folder / view.image), cv2.IMREAD_COLOR)
        if image is None:
            problems.at(shown, locate(root, ("views", i, "image")), f"cannot read {view.image}")
            continue
        images.append(cv2.cvtColor(image, cv2.COLOR_BGR2RGB))
    problems.raise_if_any()
    b = doc.board
    board = Board(b.squares, b.square, b.marker, getattr(cv2.aruco, b.dictionary))
    flanges = [Pose(v.flange.position, v.flange.quaternion) for v in doc.views]
    return images, flanges, np.array(doc.K, float), np.array(doc.dist, float), board
