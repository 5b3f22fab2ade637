"""Cell files (`cells/*.yaml`): which robot a run commands and how each device is reached.

A cell file names the backend (`fr3`: the arm through pylibfranka, a real FR3 or the franka-sim
protocol server; `fr3_standin`: the same backend's 1 kHz loop with the task's MuJoCo scene as
the plant), the robot's address and real-time mode, the wrist F/T sensor and camera with the
camera's hand-eye extrinsics, the TCP offset and payload, the limits libfranka enforces
below the envelope (collision thresholds, the torque rate), and where the operator's reset
puts the task's objects (`fixture`: what a robot knows of them without ground truth). It is
read like trees and task specs: composed safely (nothing constructed), every problem at
file:line:col with the key path, all in one pass. `crux schema --kind cell` prints its JSON Schema.

Every limit is bounded by the FR3's own (skills/hardware.py): a cell may tighten them, never
loosen them. A collision threshold above a joint's torque limit (or the force the arm can
exert) would check nothing, a torque rate above libfranka's own is refused by the arm.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import Field, ValidationError

from crux.problems import Problems, did_you_mean, validation_message
from crux.yaml_source import compose_file, locate, to_python
from fr3.robot import CollisionBehavior
from skills import hardware as hw
from skills.user_model import Quaternion, UserModel

if TYPE_CHECKING:  # skills.robot imports MuJoCo: not for validating a file
    from skills.robot import Pose

CELLS_DIR = Path("cells")
STANDIN = "fr3_standin"


def _upto(limit: float) -> Any:
    return Field(gt=0.0, le=limit)


# Per joint: the shoulder's four take up to 87 Nm, the wrist's three 12 (an error names the index).
_SHOULDER = Annotated[float, _upto(hw.TAU_MAX[0])]
_WRIST = Annotated[float, _upto(hw.TAU_MAX[4])]
assert (hw.TAU_MAX[0],) * 4 + (hw.TAU_MAX[4],) * 3 == hw.TAU_MAX
JointThresholds = tuple[_SHOULDER, _SHOULDER, _SHOULDER, _SHOULDER, _WRIST, _WRIST, _WRIST]
_F = Annotated[float, _upto(hw.MAX_FORCE)]
_M = Annotated[float, _upto(hw.MAX_TORQUE)]
WrenchThresholds = tuple[_F, _F, _F, _M, _M, _M]
Metres = Annotated[float, Field(ge=-1.0, le=1.0)]
Vector = tuple[Metres, Metres, Metres]


# The FR3 backend's defaults, the one definition (its tuples are of any length to mypy: the
# ignores below; tests/crux/test_cell_file.py validates them against these fields)
_BACKEND = CollisionBehavior()


class Collision(UserModel):
    """libfranka's setCollisionBehavior: above `lower_*` a contact is reported, above
    `upper_*` the arm stops itself (a reflex). Nm per joint; N and Nm at the TCP."""

    lower_torque: JointThresholds = _BACKEND.lower_torque  # type: ignore[assignment]
    upper_torque: JointThresholds = _BACKEND.upper_torque  # type: ignore[assignment]
    lower_force: WrenchThresholds = _BACKEND.lower_force  # type: ignore[assignment]
    upper_force: WrenchThresholds = _BACKEND.upper_force  # type: ignore[assignment]


class Frame(UserModel):
    """A pose relative to the flange: position in m, quaternion (w, x, y, z)."""

    position: Vector = (0.0, 0.0, 0.0)
    quaternion: Quaternion = (1.0, 0.0, 0.0, 0.0)


# The Franka Hand's TCP (sim/assets/fr3.xml's tcp site): the only one the backend's model has
HAND_TCP = Frame(position=(0.0, 0.0, hw.TCP_OFFSET))


class Payload(UserModel):
    """What the hand carries beyond itself (libfranka's setLoad)."""

    mass: float = Field(0.0, ge=0.0, le=hw.PAYLOAD_MAX, description="kg")
    com: Vector = Field((0.0, 0.0, 0.0), description="centre of mass in the flange frame, m")


class Robot(UserModel):
    """The arm and hand."""

    host: str | None = Field(
        None,
        pattern=r"^[A-Za-z0-9][A-Za-z0-9.:-]*$",
        max_length=253,
        description="the FCI address (backend fr3 only)",
    )
    arm: Literal["fr3", "franka_sim"] = Field(
        "fr3",
        description="what answers at `host` (backend fr3 only): an FR3's FCI, or the "
        "franka-sim protocol server (`make franka-sim` starts it)",
    )
    realtime: Literal["enforce", "ignore"] = Field(
        "enforce",
        description="libfranka's RealtimeConfig: ignore only on a kernel without real-time "
        "scheduling (the protocol server, a bench), never on a robot",
    )
    collision: Collision = Field(default_factory=Collision)
    torque_rate: float = Field(
        hw.TORQUE_RATE_MAX, gt=0.0, le=hw.TORQUE_RATE_MAX, description="Nm/s per joint"
    )
    tcp: Frame = Field(
        default_factory=lambda: HAND_TCP,
        description="the TCP in the flange frame",
    )
    payload: Payload = Field(default_factory=Payload)

    def unreachable(self, why: str) -> str:
        """Why nothing answers at `host`: libfranka's `why` speaks of an FR3's Desk and FCI,
        which mean nothing for the protocol server."""
        if self.arm == "franka_sim":
            return "no franka-sim protocol server answers there: start it with `make franka-sim`"
        return why


class FTSensor(UserModel):
    """The BOTA-DENS wrist F/T sensor (bota-driver)."""

    kind: Literal["bota"] = "bota"
    serial: str = Field(min_length=1, max_length=64)
    port: str = Field(
        min_length=1,
        max_length=253,
        description="a serial device (/dev/ttyUSB0), the sensor's IPv4 address, or dummy "
        "(bota-driver's simulated sensor, serial SN000001)",
    )


class Camera(UserModel):
    """The RealSense D405 wrist camera (pyrealsense2) and where it sits on the hand."""

    kind: Literal["realsense_d405"] = "realsense_d405"
    serial: str = Field(min_length=1, max_length=64)
    hand_eye: Frame = Field(
        default_factory=Frame,
        description="the camera's optical frame in the flange frame (crux calibrate hand-eye)",
    )


class Placement(UserModel):
    """Where an object sits once the cell is reset: its frame in the robot's base frame."""

    position: Vector
    quaternion: Quaternion = (1.0, 0.0, 0.0, 0.0)

    def pose(self) -> Pose:
        from skills.robot import Pose

        return Pose(np.array(self.position), np.array(self.quaternion))


class CellFile(UserModel):
    """One cell file."""

    cell: str = Field(pattern=r"^[A-Za-z0-9_.-]+$", max_length=100)
    description: str = ""
    backend: Literal["fr3", "fr3_standin"]
    robot: Robot = Field(default_factory=Robot)
    ft_sensor: FTSensor | None = None
    camera: Camera | None = None
    fixture: dict[str, Placement] | None = Field(
        None,
        description="each task object's pose in the base frame after the operator's reset "
        "(backend fr3): crux collect --cell's reset and crux demo record --cell's object frames",
    )


def cell_schema() -> dict[str, Any]:
    """The JSON Schema of a cell file."""
    schema = CellFile.model_json_schema(ref_template="#/$defs/{model}")
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        **schema,
        "title": "Crux cell",
    }


def _fields(loc: tuple[str | int, ...]) -> list[str]:
    """The keys the model takes at `loc` (for did-you-mean)."""
    model: Any = CellFile
    for part in loc:
        field = getattr(model, "model_fields", {}).get(str(part))
        if field is None:
            return []
        model = field.annotation
        if not hasattr(model, "model_fields"):  # X | None
            model = next(
                (a for a in getattr(model, "__args__", ()) if hasattr(a, "model_fields")), None
            )
    return list(getattr(model, "model_fields", {}))


# What each fixed-length list holds, by key (its length is the count): a list of the wrong
# length is one problem at the list, not one per missing index.
_N, _NM = "N", "Nm"
_VALUES: dict[str, tuple[str, ...]] = {
    **dict.fromkeys(("lower_torque", "upper_torque"), (_NM,) * 7),
    **dict.fromkeys(("lower_force", "upper_force"), (_N, _N, _N, _NM, _NM, _NM)),
    **dict.fromkeys(("position", "com"), ("m",) * 3),
    "quaternion": ("w", "x", "y", "z"),
}


def _values(key: str) -> str:
    """'6 values (N, N, N, Nm, Nm, Nm)' or '7 values (Nm each)'."""
    held = _VALUES[key]
    each = f"{held[0]} each" if len(set(held)) == 1 else ", ".join(held)
    return f"{len(held)} values ({each})"


def _wrong_length(e: Any) -> tuple[str | int, ...] | None:
    """The list's loc where `e` says a fixed-length list has too few or too many values."""
    loc = tuple(e["loc"])
    if e["type"] == "too_long" and loc and str(loc[-1]) in _VALUES:
        return loc
    if e["type"] == "missing" and len(loc) > 1 and isinstance(loc[-1], int):
        return loc[:-1] if str(loc[-2]) in _VALUES else None
    return None


def _report(err: ValidationError, root: yaml.Node, shown: str, problems: Problems) -> None:
    errors = err.errors(include_url=False)
    short = {lst: len(e["input"]) for e in errors if (lst := _wrong_length(e)) is not None}
    said: set[tuple[str | int, ...]] = set()
    for e in errors:
        loc = tuple(e["loc"])
        lst = next((lst for lst in short if loc[: len(lst)] == lst), None)
        if lst is not None:  # one problem at the list, its values' own wait for the right count
            if lst not in said:
                said.add(lst)
                where = ".".join(str(p) for p in lst)
                count = f"{_values(str(lst[-1]))}, got {short[lst]}"
                problems.at(shown, locate(root, lst), f"'{where}': {count}")
            continue
        hint = ""
        at_key = e["type"] in ("extra_forbidden", "missing")  # the key itself; else its value
        if e["type"] == "extra_forbidden":
            hint = did_you_mean(str(loc[-1]), _fields(loc[:-1]))
        problems.at(shown, locate(root, loc, key=at_key), validation_message(e), hint=hint)


def _cross_check(cell: CellFile, root: yaml.Node, shown: str, problems: Problems) -> None:
    """What one field says about another: the host the backend needs, devices the stand-in
    has of its own, thresholds in order."""
    if cell.backend == "fr3" and cell.robot.host is None:
        problems.at(
            shown,
            locate(root, ("robot",), key=True),
            "'robot.host' is required for backend 'fr3'",
            hint="the FCI address of the arm (127.0.0.1 for the franka-sim server)",
        )
    robot = cell.robot
    if cell.backend == "fr3" and robot.arm == "fr3" and robot.realtime == "ignore":
        problems.at(
            shown,
            locate(root, ("robot", "realtime")),
            "'robot.realtime': 'ignore' is for the franka-sim server or a bench, never a robot",
            hint="run the robot's PC on a real-time kernel (docs/hardware.md) and keep 'enforce'",
        )
    if not (
        np.allclose(robot.tcp.position, HAND_TCP.position, atol=1e-6)
        and np.allclose(robot.tcp.quaternion, HAND_TCP.quaternion, atol=1e-6)
    ):
        problems.at(
            shown,
            locate(root, ("robot", "tcp"), key=True),
            f"'robot.tcp': the backend's model has the Franka Hand's TCP only, {HAND_TCP.position} "
            "from the flange (sim/assets/fr3.xml's tcp site)",
            hint="remove 'robot.tcp'; another tool needs its own model of the hand",
        )
    if cell.backend == STANDIN:
        for key in ("host", "realtime", "arm"):
            if key in cell.robot.model_fields_set:
                problems.at(
                    shown,
                    locate(root, ("robot", key), key=True),
                    f"'robot.{key}': the stand-in is no network robot",
                    hint="remove it, or use backend 'fr3'",
                )
        if "fixture" in cell.model_fields_set:
            problems.at(
                shown,
                locate(root, ("fixture",), key=True),
                "'fixture': the stand-in's objects are where its scene puts them",
                hint="remove it, or use backend 'fr3'",
            )
        for key in ("ft_sensor", "camera"):
            if key in cell.model_fields_set:
                problems.at(
                    shown,
                    locate(root, (key,), key=True),
                    f"'{key}': the stand-in reads the simulated scene's own",
                    hint="remove it, or use backend 'fr3'",
                )
    c = cell.robot.collision
    for low, high in (("lower_torque", "upper_torque"), ("lower_force", "upper_force")):
        for i, (a, b) in enumerate(zip(getattr(c, low), getattr(c, high), strict=True)):
            if a > b:
                problems.at(
                    shown,
                    locate(root, ("robot", "collision", low, i)),
                    f"'robot.collision.{low}.{i}': {a:g} is above {high}'s {b:g}",
                    hint="a contact is reported before the arm stops for it",
                )


class CellUnfit(ValueError):
    """A task cannot run this way on this cell (no scene to simulate, no fixture poses)."""


def fixture_poses(cell: CellFile, shown: str, objects: list[str]) -> dict[str, Pose]:
    """The cell file's fixture poses of the task's `objects` (a robot has no ground truth)."""
    missing = [name for name in objects if name not in (cell.fixture or {})]
    if missing:
        raise CellUnfit(
            f"{shown}: 'fixture' has no pose for {', '.join(missing)}: on a robot each object "
            "is where the operator's reset puts it, its pose in the base frame given there "
            "(docs/hardware.md)"
        )
    assert cell.fixture is not None
    return {name: cell.fixture[name].pose() for name in objects}


def cell_path(spec: str) -> Path:
    """`spec` itself if it is a file or ends in .yaml, else cells/<spec>.yaml."""
    path = Path(spec)
    if path.is_file() or path.suffix in (".yaml", ".yml"):
        return path
    return CELLS_DIR / f"{spec}.yaml"


def load_cell(spec: str | Path, problems: Problems) -> CellFile | None:
    """The validated cell file `spec` (a path, or NAME for cells/NAME.yaml); None with every
    problem recorded."""
    path = cell_path(str(spec))
    shown = str(path)
    if not path.is_file():
        problems.at(shown, None, f"no cell file {shown}", hint="see cells/ for examples")
        return None
    before = len(problems)
    root = compose_file(path, shown, problems)
    if root is None:
        return None
    if not isinstance(root, yaml.MappingNode):
        problems.at(shown, root.start_mark, "a cell file must be a mapping")
        return None
    try:
        cell = CellFile.model_validate(to_python(root, lambda s: s.value))
    except ValidationError as err:
        _report(err, root, shown, problems)
        return None
    _cross_check(cell, root, shown, problems)
    return cell if len(problems) == before else None
