"""The franka-sim protocol server the hardware backend's tests run against
(tests/support/franka_sim.py): the cell's FR3 model as it accepts it, served on loopback only,
stopped with nothing left running."""

from __future__ import annotations

import os
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
from franka_sim import (
    FRANKA_SIM_GROUP,
    GRIPPER_PORT,
    LIVE_LOOP,
    ROBOT_PORT,
    VENV,
    running_franka_sim,
)

from sim.franka_sim_model import CELL_MJCF, write_franka_sim_mjcf

pytestmark = [FRANKA_SIM_GROUP, LIVE_LOOP]


def test_model_is_the_cells_arm_with_links_renamed(tmp_path: Path) -> None:
    out = write_franka_sim_mjcf(tmp_path / "fr3.xml")
    cell, served = (
        mujoco.MjModel.from_xml_path(str(CELL_MJCF)),
        mujoco.MjModel.from_xml_path(str(out)),
    )
    for i in range(8):
        assert served.body(f"fr3_link{i}").id == cell.body(f"link{i}").id
    assert cell.nbody == served.nbody and cell.njnt == served.njnt
    np.testing.assert_array_equal(cell.body_pos, served.body_pos)
    np.testing.assert_array_equal(cell.body_mass, served.body_mass)
    np.testing.assert_array_equal(cell.jnt_range, served.jnt_range)


def test_model_refuses_a_file_without_the_links(tmp_path: Path) -> None:
    bare = tmp_path / "bare.xml"
    ET.ElementTree(
        ET.fromstring("<mujoco><worldbody><body name='link0'/></worldbody></mujoco>")
    ).write(bare)
    with pytest.raises(ValueError, match="expected bodies link0..link7, found 1"):
        write_franka_sim_mjcf(tmp_path / "out.xml", bare)


def _listeners() -> dict[int, str]:
    """Listening TCP ports of this machine -> their local address (hex, as /proc has it)."""
    found = {}
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        if state == "0A":  # LISTEN
            addr, port = local.split(":")
            found[int(port, 16)] = addr
    return found


@pytest.mark.skipif(not VENV.is_dir(), reason="no franka-sim venv: `make test` makes it")
def test_serves_on_loopback_then_stops_leaving_nothing(tmp_path: Path) -> None:
    with running_franka_sim(tmp_path) as server:
        listening = _listeners()
        assert listening[ROBOT_PORT] == listening[GRIPPER_PORT] == "0100007F"  # 127.0.0.1
        busy = pytest.raises(RuntimeError, match=f"127.0.0.1:{ROBOT_PORT} is already served")
        with busy, running_franka_sim(tmp_path / "second"):
            pass
        pid = server.pid
    with pytest.raises(ProcessLookupError):
        os.killpg(pid, 0)  # the whole group is gone
    deadline = time.monotonic() + 5.0  # and its ports with it (the kernel closes them after
    while {ROBOT_PORT, GRIPPER_PORT} & set(_listeners()) and time.monotonic() < deadline:
        time.sleep(0.1)  # the group is gone: once seen 1337 still listed right after)
    assert not {ROBOT_PORT, GRIPPER_PORT} & set(_listeners())
    assert "Server ready" in server.log.read_text()
