"""Cell files (crux/cell_file.py): the shipped cells load and match the schema; every problem is
reported at file:line:col; a cell may tighten the FR3's limits (skills/hardware.py), never
loosen them."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from dataclasses import astuple
from pathlib import Path

import jsonschema
import pytest
import yaml
from project import ROOT

from crux.cell_file import CellFile, Collision, cell_schema, load_cell
from crux.problems import Problems
from fr3.robot import CollisionBehavior
from skills import hardware as hw

CRUX = str(Path(sys.executable).parent / "crux")
CELLS = sorted((ROOT / "cells").glob("*.yaml"))
STANDIN = "cell: c\nbackend: fr3_standin\n"


def problems_of(tmp_path: Path, text: str) -> list[str]:
    path = tmp_path / "cell.yaml"
    path.write_text(textwrap.dedent(text))
    found = Problems()
    cell = load_cell(path, found)
    assert (cell is None) == bool(found)
    return [str(p).replace(str(path), "cell.yaml") for p in sorted(found, key=lambda p: p.line)]


@pytest.mark.parametrize("path", CELLS, ids=lambda p: p.name)
def test_shipped_cells_load_and_match_the_schema(path: Path) -> None:
    found = Problems()
    assert load_cell(path, found) is not None, found
    jsonschema.validate(yaml.safe_load(path.read_text()), cell_schema())


def test_the_three_shipped_cells() -> None:
    names = {p.stem for p in CELLS}
    assert {"fr3_example", "franka_sim", "fr3_standin"} <= names


def test_defaults_are_the_hardware_limits() -> None:
    c = Collision()
    assert c.upper_torque == hw.TAU_MAX and max(c.upper_force[3:]) == hw.MAX_TORQUE
    Collision.model_validate(c.model_dump())  # raises if a default breaks the schema's bounds
    assert astuple(CollisionBehavior()) == tuple(c.model_dump().values())  # and are its own
    assert CellFile(cell="c", backend="fr3_standin").robot.torque_rate == hw.TORQUE_RATE_MAX


def test_tighter_limits_are_taken(tmp_path: Path) -> None:
    text = STANDIN + "robot:\n  torque_rate: 250.0\n  collision:\n"
    text += "    upper_torque: [40, 40, 40, 40, 8, 8, 8]\n    lower_torque: [5, 5, 5, 5, 2, 2, 2]\n"
    assert problems_of(tmp_path, text) == []


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (  # a wrist threshold above the wrist's 12 Nm
            STANDIN + "robot:\n  collision:\n    upper_torque: [87, 87, 87, 87, 12, 20, 12]\n",
            "cell.yaml:5:40: 'robot.collision.upper_torque.5': Input should be less than or "
            "equal to 12",
        ),
        (  # above libfranka's own torque rate
            STANDIN + "robot:\n  torque_rate: 2000\n",
            "cell.yaml:4:16: 'robot.torque_rate': Input should be less than or equal to 1000",
        ),
        (
            STANDIN + "robot:\n  collision:\n    upper_force: [300, 100, 100, 20, 20, 20]\n",
            "cell.yaml:5:19: 'robot.collision.upper_force.0': Input should be less than or equal "
            "to 260",
        ),
        (
            STANDIN + "robot:\n  payload: {mass: 5}\n",
            "cell.yaml:4:19: 'robot.payload.mass': Input should be less than or equal to 3",
        ),
    ],
)
def test_a_cell_never_loosens_the_hardware_limits(tmp_path: Path, text: str, expected: str) -> None:
    found = problems_of(tmp_path, text)
    assert len(found) == 1 and found[0].startswith(expected), found


def test_problems_are_located_all_at_once(tmp_path: Path) -> None:
    found = problems_of(
        tmp_path,
        """\
        cell: bad cell
        backend: fr3
        robot:
          hots: 10.0.0.2
          realtime: yes
        camera:
          serial: 1234
        """,
    )
    assert found == [
        "cell.yaml:1:7: 'cell': String should match pattern '^[A-Za-z0-9_.-]+$', got 'bad cell'",
        "cell.yaml:4:3: unknown key 'robot.hots' (did you mean 'host'?)",
        "cell.yaml:5:13: 'robot.realtime': Input should be 'enforce' or 'ignore', got True",
        "cell.yaml:7:11: 'camera.serial': Input should be a valid string, got 1234",
    ]


def test_cross_field_problems(tmp_path: Path) -> None:
    assert problems_of(tmp_path, "cell: c\nbackend: fr3\n") == [
        "cell.yaml:1:1: 'robot.host' is required for backend 'fr3' (the FCI address of the arm "
        "(127.0.0.1 for the franka-sim server))"
    ]
    found = problems_of(
        tmp_path,
        STANDIN + "robot:\n  host: 127.0.0.1\n  collision:\n"
        "    lower_torque: [50, 20, 18, 18, 10, 10, 10]\n"
        "    upper_torque: [40, 87, 87, 87, 12, 12, 12]\n"
        "ft_sensor: {serial: a, port: b}\n",
    )
    assert found[0].startswith("cell.yaml:4:3: 'robot.host': the stand-in is no network robot")
    assert found[1].startswith("cell.yaml:6:20: 'robot.collision.lower_torque.0': 50 is above")
    assert found[2].startswith("cell.yaml:8:1: 'ft_sensor': the stand-in reads the simulated")


def test_a_robot_runs_real_time_with_the_hands_tcp(tmp_path: Path) -> None:
    """A cell file cannot take the robot off the real-time kernel, nor name a TCP the
    backend's model does not have (it would fail at the first run instead)."""
    fr3 = "cell: c\nbackend: fr3\nrobot:\n  host: 10.0.0.2\n"
    (found,) = problems_of(tmp_path, fr3 + "  realtime: ignore\n")
    assert found.startswith("cell.yaml:5:13: 'robot.realtime': 'ignore' is for the franka-sim")
    assert problems_of(tmp_path, fr3 + "  arm: franka_sim\n  realtime: ignore\n") == []
    (found,) = problems_of(tmp_path, fr3 + "  tcp: {position: [0, 0, 0.12]}\n")
    assert found.startswith("cell.yaml:5:3: 'robot.tcp': the backend's model has the Franka")
    assert problems_of(tmp_path, fr3 + "  tcp: {position: [0, 0, 0.1034]}\n") == []


def test_unsafe_yaml_is_refused(tmp_path: Path) -> None:
    found = problems_of(tmp_path, STANDIN + "description: !!python/object:os.system x\n")
    assert found == [
        "cell.yaml:3:14: tag '!!python/object:os.system' is not allowed: trees hold plain YAML "
        "data only, nothing is constructed"
    ]


def test_crux_validate_and_schema_take_a_cell(tmp_path: Path) -> None:
    def crux(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([CRUX, *args], cwd=ROOT, capture_output=True, text=True, timeout=60)

    ok = crux("validate", "--cell", "cells/fr3_example.yaml")
    assert ok.returncode == 0 and ok.stdout == "cells/fr3_example.yaml: ok\n", ok.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text(STANDIN + "robot:\n  torque_rate: 2000\n")
    refused = crux("validate", "--cell", str(bad))
    assert refused.returncode == 2
    assert f"{bad}:4:16: 'robot.torque_rate'" in refused.stderr
    schema = crux("schema", "--kind", "cell")
    assert schema.returncode == 0 and '"title": "Crux cell"' in schema.stdout


def test_a_list_of_the_wrong_length_is_one_problem_at_the_list(tmp_path: Path) -> None:
    found = problems_of(
        tmp_path,
        STANDIN + "robot:\n  collision:\n    lower_force: [300, 20]\n"
        "    upper_torque: [87, 87, 87, 87, 12, 12, 12, 12]\n"
        "  tcp: {quaternion: [1, 0, 0]}\n  payload: {com: [0, 0]}\n",
    )
    assert found == [
        "cell.yaml:5:18: 'robot.collision.lower_force': 6 values (N, N, N, Nm, Nm, Nm), got 2",
        "cell.yaml:6:19: 'robot.collision.upper_torque': 7 values (Nm each), got 8",
        "cell.yaml:7:21: 'robot.tcp.quaternion': 4 values (w, x, y, z), got 3",
        "cell.yaml:8:18: 'robot.payload.com': 3 values (m each), got 2",
    ]
    right = STANDIN + "robot:\n  collision:\n    lower_force: [20, 20, 20, 15, 15, 15]\n"
    assert problems_of(tmp_path, right + "    upper_torque: [87, 87, 87, 87, 12, 12, 12]\n") == []


def test_the_standin_has_no_arm_to_name(tmp_path: Path) -> None:
    found = problems_of(tmp_path, STANDIN + "robot:\n  arm: franka_sim\n")
    assert found == [
        "cell.yaml:4:3: 'robot.arm': the stand-in is no network robot (remove it, or use "
        "backend 'fr3')"
    ]
