"""`crux robot check --cell FILE` in real subprocesses: against the franka-sim protocol server the
robot and the gripper answer; the template cell names each device that does not, and why, with
exit 2 and no traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from franka_sim import FRANKA_SIM_GROUP, LIVE_LOOP, FrankaSim, franka_sim  # noqa: F401 (the fixture)
from project import ROOT

pytestmark = [FRANKA_SIM_GROUP, LIVE_LOOP]  # 127.0.0.x: no other test's server may answer meanwhile

CRUX = str(Path(sys.executable).parent / "crux")


def check(cell: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [CRUX, "robot", "check", "--cell", str(cell)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_the_template_names_every_device_that_did_not_answer() -> None:
    done = check("cells/fr3_example.yaml")
    assert done.returncode == 2
    lines = dict(
        line.split(maxsplit=1) for line in done.stdout.replace("F/T sensor", "F/T").splitlines()
    )
    assert lines["robot"].startswith("FAILED  could not reach 127.0.0.2: Connection to FCI refused")
    assert lines["gripper"].startswith("FAILED  could not reach 127.0.0.2")
    assert lines["F/T"] == (
        "FAILED  BFT-DENS-IND2-B4-0000 at /dev/ttyUSB0: /dev/ttyUSB0 cannot be "
        "opened; Device not found, check if the device is connected properly"
    )
    assert lines["camera"] == "FAILED  no RealSense with serial 000000000000 (connected: none)"
    assert done.stderr == "not ready: robot, gripper, F/T sensor, camera\n"


def test_without_the_fr3_extra_each_device_names_it() -> None:
    """The libraries blocked from importing (as on a sim-only install): one line per device,
    naming the extra, no traceback."""
    libraries = ["pylibfranka", "bota_driver", "pyrealsense2"]
    blocked = f"import sys; sys.modules.update(dict.fromkeys({libraries}))"
    run = f"{blocked}; from crux.__main__ import main; main()"
    done = subprocess.run(
        [sys.executable, "-c", run, "robot", "check", "--cell", "cells/fr3_example.yaml"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    extra = "is not installed: pip install 'crux[fr3]'"
    assert done.stdout.splitlines() == [
        f"robot       FAILED  pylibfranka {extra} (the arm and hand: libfranka's bindings)",
        f"gripper     FAILED  pylibfranka {extra} (the arm and hand: libfranka's bindings)",
        f"F/T sensor  FAILED  bota_driver {extra} (bota-driver: the BOTA-DENS wrist F/T sensor)",
        f"camera      FAILED  pyrealsense2 {extra} (pyrealsense2: the RealSense D405 wrist camera)",
    ]


def test_the_simulated_bota_sensor_answers(tmp_path: Path) -> None:
    cell = tmp_path / "dummy.yaml"
    cell.write_text(
        "cell: d\nbackend: fr3\nrobot: {host: 127.0.0.2}\n"
        "ft_sensor: {serial: SN000001, port: dummy}\n"
    )
    done = check(cell)
    assert done.returncode == 2
    ft = done.stdout.splitlines()[2]
    assert ft.startswith("F/T sensor  ok      SN000001 at dummy: |F| ")
    assert ft.endswith(" Nm untared, 25.0 C, a frame every 3.7 ms")


def test_without_the_protocol_server_its_cell_says_to_start_it(tmp_path: Path) -> None:
    cell = tmp_path / "franka_sim.yaml"  # the shipped cell at an address nothing serves
    cell.write_text((ROOT / "cells/franka_sim.yaml").read_text().replace("127.0.0.1", "127.0.0.3"))
    done = check(cell)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    why = "no franka-sim protocol server answers there: start it with `make franka-sim`"
    assert done.stdout.splitlines() == [
        f"robot    FAILED  could not reach 127.0.0.3: {why}",
        f"gripper  FAILED  could not reach 127.0.0.3: {why}",
    ]


def test_against_the_protocol_server_the_robot_and_gripper_answer(
    franka_sim: FrankaSim,  # noqa: F811
) -> None:
    done = check("cells/franka_sim.yaml")
    assert done.returncode == 0, done.stdout + done.stderr
    robot, gripper = done.stdout.splitlines()
    assert robot.startswith("robot    ok      127.0.0.1: mode Idle, q = [")
    assert gripper == "gripper  ok      127.0.0.1: width 80.0 of 80.0 mm"


def test_the_standin_and_a_bad_cell(tmp_path: Path) -> None:
    done = check("cells/fr3_standin.yaml")
    assert done.returncode == 0 and done.stdout.startswith("robot  ok      the stand-in")
    bad = tmp_path / "bad.yaml"
    bad.write_text("cell: b\nbackend: fr4\n")
    refused = check(bad)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert f"{bad}:2:10: 'backend': Input should be 'fr3' or 'fr3_standin'" in refused.stderr


@pytest.mark.skipif(Path("/sys/kernel/realtime").exists(), reason="a real-time kernel")
def test_a_robot_that_answers_on_a_kernel_without_real_time_is_named_so(
    franka_sim: FrankaSim,  # noqa: F811
    tmp_path: Path,
) -> None:
    cell = tmp_path / "enforce.yaml"
    cell.write_text("cell: e\nbackend: fr3\nrobot: {host: 127.0.0.1, realtime: enforce}\n")
    done = check(cell)
    assert done.returncode == 2
    robot, gripper = done.stdout.splitlines()
    assert (
        robot == "robot    FAILED  127.0.0.1: Running kernel does not have realtime capabilities."
    )
    assert gripper.startswith("gripper  ok")
