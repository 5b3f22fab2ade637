"""From a cell file to the FR3 backend (fr3/cell.py): the loop's limits, and every device
that is absent or unreachable here named, with what to do, instead of a traceback."""

from __future__ import annotations

import pytest

from crux.cell_file import CellFile, load_cell
from crux.evaluation.trial import cell_drive
from crux.problems import Problems
from fr3.cell import loop_config, open_robot, standin_drive
from fr3.connection import DeviceUnavailable


def cell(name: str) -> CellFile:
    problems = Problems()
    loaded = load_cell(f"cells/{name}.yaml", problems)
    assert loaded is not None, problems
    return loaded


def test_the_loop_takes_the_cells_collision_thresholds_and_torque_rate() -> None:
    standin = cell("fr3_standin")
    config = loop_config(standin)
    assert config.collision.upper_torque == tuple(standin.robot.collision.upper_torque)
    assert config.collision.lower_force == tuple(standin.robot.collision.lower_force)
    assert config.torque_rate == standin.robot.torque_rate
    assert callable(standin_drive(standin))


def test_the_example_cell_names_the_absent_sensor_before_touching_the_arm() -> None:
    with pytest.raises(DeviceUnavailable) as err:
        open_robot(cell("fr3_example"))
    assert str(err.value) == (
        "the F/T sensor BFT-DENS-IND2-B4-0000 at /dev/ttyUSB0: /dev/ttyUSB0 cannot be opened; "
        "Device not found, check if the device is connected properly"
    )
    no_ft = cell("fr3_example").model_copy(update={"ft_sensor": None})
    with pytest.raises(DeviceUnavailable, match=r"^no RealSense with serial 000000000000 "):
        open_robot(no_ft)


def test_with_the_sensor_open_the_unreachable_arm_is_named() -> None:
    """bota-driver's simulated sensor (`port: dummy`) opens first; the arm at the template's
    placeholder host does not answer, and that is what the error names."""
    example = cell("fr3_example")
    assert example.ft_sensor is not None
    dummy = example.ft_sensor.model_copy(update={"serial": "SN000001", "port": "dummy"})
    with pytest.raises(DeviceUnavailable, match=r"^the FR3 at 127\.0\.0\.2: "):
        open_robot(example.model_copy(update={"ft_sensor": dummy, "camera": None}))


def test_an_unreachable_robot_is_named_by_its_host() -> None:
    bare = cell("fr3_example").model_copy(update={"ft_sensor": None, "camera": None})
    with pytest.raises(DeviceUnavailable, match=r"^the FR3 at 127\.0\.0\.2: "):
        open_robot(bare)


def test_an_absent_protocol_server_says_to_start_it() -> None:
    """The cell's `robot.arm` says the protocol server, not an FR3, should answer."""
    absent = cell("franka_sim").robot.model_copy(update={"host": "127.0.0.3"})
    with pytest.raises(DeviceUnavailable) as err:
        open_robot(cell("franka_sim").model_copy(update={"robot": absent}))
    assert str(err.value) == (
        "the FR3 at 127.0.0.3: no franka-sim protocol server answers there: start it with "
        "`make franka-sim`"
    )


def test_an_evaluation_needs_the_standin_cell() -> None:
    with pytest.raises(ValueError, match="an evaluation needs a scene: backend fr3_standin"):
        cell_drive("cells/franka_sim.yaml")
