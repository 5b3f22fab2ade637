"""A real one-node Ray cluster for the tests that send work to one (`--ray ADDRESS`).

`ray start --head` runs in its own session with Ray's token authentication on
(`RAY_AUTH_MODE=token`, the default from Ray 2.61): the token is made here, written to a
private file and handed to the head and to this process's Ray client through
`RAY_AUTH_TOKEN_PATH`, as a user would for a real cluster (docs/results.md). Stopping it
kills the whole session; a head that already exited is not an error.
"""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

BIN = Path(sys.executable).parent
AUTH_VARS = ("RAY_AUTH_MODE", "RAY_AUTH_TOKEN_PATH")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _kill_session(proc: subprocess.Popen[bytes]) -> None:
    """SIGKILL the head's session (head, raylet, GCS, workers); gone already is fine."""
    with suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


@contextmanager
def ray_cluster(cpus: int = 2) -> Iterator[str]:
    """A Ray head of `cpus` CPUs on 127.0.0.1 in a private temp dir; yields its address.

    While it runs, this process's environment carries the auth variables, so `ray.init`
    here (and the workers the cluster starts) authenticate with the cluster's token."""
    if not (BIN / "ray").is_file():
        raise RuntimeError("ray is not installed in this environment: pip install -e '.[ray]'")
    temp = tempfile.mkdtemp(prefix="ray", dir="/tmp")  # short: Ray's socket paths have a limit
    token = Path(temp) / "auth_token"
    token.write_text(secrets.token_hex(32))
    token.chmod(0o600)
    auth = {"RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN_PATH": str(token)}
    saved = {k: os.environ.get(k) for k in AUTH_VARS}
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), **auth}
    port = _free_port()
    names = ("ray-client-server-port", "dashboard-agent-listen-port", "metrics-export-port")
    ports = [f"--{name}={_free_port()}" for name in names]
    log = Path(temp) / "head.log"  # a file, not a pipe: nobody reads it after start-up
    with open(log, "w") as fh:
        proc = subprocess.Popen(
            [str(BIN / "ray"), "start", "--head", "--block", "--node-ip-address=127.0.0.1",
             f"--port={port}", f"--num-cpus={cpus}", "--include-dashboard=false",
             "--disable-usage-stats", "--object-store-memory=100000000", f"--temp-dir={temp}",
             *ports],
            env=env, start_new_session=True, stdout=fh, stderr=subprocess.STDOUT,
        )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while "Ray runtime started" not in log.read_text():
            if proc.poll() is not None:
                raise RuntimeError(f"ray start --head exited:\n{log.read_text()[-2000:]}")
            if time.monotonic() > deadline:
                raise RuntimeError("the Ray head did not start in 120 s")
            time.sleep(0.2)
        os.environ.update(auth)
        yield f"127.0.0.1:{port}"
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        _kill_session(proc)
        shutil.rmtree(temp, ignore_errors=True)
