"""A franka-sim protocol server on loopback for a test session: the Franka network protocol over
MuJoCo, in its own venv (`.venv-franka-sim`, made by `make test` from
requirements-franka-sim.lock), as a separate process, as a robot would be.

Use: import the fixture into the test module and put the module in the `franka_sim` xdist
group (the server's ports, 1337 robot and 1338 gripper, are fixed by libfranka's protocol: one
server per machine, so every test that needs it runs on one worker)::

    from franka_sim import FRANKA_SIM_GROUP, franka_sim  # noqa: F401 (the fixture)

    pytestmark = FRANKA_SIM_GROUP

    def test_state(franka_sim): ...  # franka_sim.host is the robot's address

The server's model is the cell's FR3 (sim/franka_sim_model.py writes it; no download). It
starts in a process group of its own and is stopped with SIGINT (its ordered shutdown), then
SIGKILL to the whole group after a grace period: nothing is left running. Without the venv the
tests skip, saying how to make it, except under CI (CI=true), where they fail.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import pytest
from project import ROOT

from sim.franka_sim_model import write_franka_sim_mjcf

VENV = ROOT / ".venv-franka-sim"
SERVE = ROOT / "tests" / "support" / "franka_sim_serve.py"
HOST = "127.0.0.1"
ROBOT_PORT, GRIPPER_PORT = 1337, 1338  # libfranka's, fixed
STARTUP_S = 90.0  # a cold start on 2 busy cores: imports mujoco and builds the model
STOP_GRACE_S = 20.0  # the server's own shutdown watchdog forces it out at 15 s
FRANKA_SIM_GROUP = pytest.mark.xdist_group("franka_sim")
LIVE_LOOP = pytest.mark.live_loop  # `make test` runs these on their own (tests/conftest.py)


@dataclass(frozen=True)
class FrankaSim:
    """A running server: `host` is the robot's (and the gripper's) address; `pid` leads the
    server's process group."""

    host: str
    pid: int
    log: Path
    mjcf: Path


def _listening(port: int) -> bool:
    with socket.socket() as sock:
        sock.settimeout(0.2)
        return sock.connect_ex((HOST, port)) == 0


def _tail(log: Path, lines: int = 30) -> str:
    text = log.read_text(errors="replace") if log.is_file() else ""
    return "\n".join(text.splitlines()[-lines:])


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """SIGINT to the group (the server's ordered shutdown), then SIGKILL to what is left."""
    for sig, wait_s in ((signal.SIGINT, STOP_GRACE_S), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            continue
        with contextlib.suppress(ProcessLookupError):  # a member that outlived the leader
            os.killpg(proc.pid, signal.SIGKILL)
        return


@contextmanager
def running_franka_sim(workdir: Path) -> Iterator[FrankaSim]:
    """Start the server with its log and model in `workdir`, wait until it serves (the
    protocol's real Connect handshake, through franka-sim's own probe), stop it on exit."""
    python = VENV / "bin" / "python"
    if not python.is_file():
        raise FileNotFoundError(f"no franka-sim venv at {VENV}: run `make {VENV.name}/.installed`")
    for port in (ROBOT_PORT, GRIPPER_PORT):
        if _listening(port):
            raise RuntimeError(f"{HOST}:{port} is already served (another franka-sim?): stop it")
    mjcf = write_franka_sim_mjcf(workdir / "fr3.xml")
    log = workdir / "franka-sim.log"
    env = {**os.environ, "FR3_MJCF": str(mjcf)}
    with log.open("wb") as out:
        # -P: the script's folder (tests/support, which has this franka_sim.py) stays off
        # sys.path, so `import franka_sim` finds the server's package.
        proc = subprocess.Popen(
            [str(python), "-P", str(SERVE)],
            cwd=workdir,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    try:
        _wait_ready(proc, log)
        yield FrankaSim(HOST, proc.pid, log, mjcf)
    finally:
        _stop(proc)


def _wait_ready(proc: subprocess.Popen[bytes], log: Path) -> None:
    """Until franka-sim's own probe (which retries connecting) completes a handshake."""
    deadline = time.monotonic() + STARTUP_S
    check = [str(VENV / "bin" / "franka-sim-check"), "--host", HOST, "--timeout", "10"]
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"franka-sim exited with {proc.returncode}:\n{_tail(log)}")
        if subprocess.run(check, capture_output=True, timeout=30).returncode == 0:
            return
    raise RuntimeError(f"franka-sim did not serve within {STARTUP_S:.0f} s:\n{_tail(log)}")


@pytest.fixture(scope="module")
def franka_sim(tmp_path_factory: pytest.TempPathFactory) -> Iterator[FrankaSim]:
    """A franka-sim server for the test module: a robot fresh from power-on per module (it
    starts in about a second)."""
    if not (VENV / "bin" / "python").is_file():
        why = f"no franka-sim venv ({VENV.name}): `make test` makes it"
        if os.environ.get("CI"):
            pytest.fail(why)
        pytest.skip(why)
    with running_franka_sim(tmp_path_factory.mktemp("franka-sim")) as server:
        yield server
