"""What hostile requests cost `crux perception serve`, before and after the hardening (issue 20).

The old server runs from a temporary git worktree of `--old` (outside the repository), the new
one from this checkout, each as its own process, interleaved per repetition. Per input: the
answer (HTTP status, or what the socket did), the time from the first byte sent to the answer
(capped: a server that never answers shows the cap), and the server process's peak RSS growth
during the request (VmHWM after, less VmRSS before, the peak reset through clear_refs). Also
the server's threads while 200 idle connections are open, and a well-formed /segment for
reference.

    .venv/bin/python bench/server_hardening.py [--old 94a9182] [--reps 3] [--slow-cap 35]
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import io
import json
import os
import platform
import select
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SERVE = (
    "import sys; sys.path.insert(0, sys.argv[1]);"
    "import skills.perception.service_server as m;"
    "s = m.make_server('classical', '127.0.0.1', 0);"
    "print(s.url, m.__file__, flush=True); s.serve_forever()"
)


@dataclass
class Server:
    name: str
    proc: subprocess.Popen[str]
    port: int

    def status(self, field: str) -> int:
        """A /proc/PID/status number (kB for memory)."""
        for line in Path(f"/proc/{self.proc.pid}/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
        raise KeyError(field)

    def reset_peak(self) -> int:
        Path(f"/proc/{self.proc.pid}/clear_refs").write_text("5")  # VmHWM := VmRSS
        return self.status("VmRSS")


def start(name: str, tree: Path) -> Server:
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-c", SERVE, str(tree)], cwd=tree, env=env, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    assert proc.stdout is not None
    url, module = proc.stdout.readline().split()
    assert Path(module).is_relative_to(tree), (module, tree)  # the checkout it should run
    return Server(name, proc, int(url.rsplit(":", 1)[1]))


def _answer(sock: socket.socket, deadline: float) -> str:
    """The status code of what the server sends until it closes, or why there is none."""
    data = b""
    try:
        while time.monotonic() < deadline:
            if not select.select([sock], [], [], max(0.0, deadline - time.monotonic()))[0]:
                break
            chunk = sock.recv(65536)
            if not chunk:
                break
            data += chunk
    except ConnectionResetError:
        return "reset"
    if not data:
        return "no answer" if time.monotonic() >= deadline else "closed"
    return data.split(b" ", 2)[1].decode()


def head(path: str, length: int | str, ctype: str = "application/json") -> bytes:
    return (
        f"POST {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: {ctype}\r\n"
        f"Content-Length: {length}\r\nConnection: close\r\n\r\n"
    ).encode()


def post(body: bytes, path: str = "/segment", ctype: str = "application/json") -> Callable:
    def send(sock: socket.socket, cap: float) -> str:
        sock.sendall(head(path, len(body), ctype) + body)
        return _answer(sock, time.monotonic() + cap)

    return send


def negative_length(sock: socket.socket, cap: float) -> str:
    """Content-Length: -1 and 100 MB after it (the old server read to EOF, past the cap)."""
    sock.sendall(head("/segment", -1))
    if select.select([sock], [], [], 0.5)[0]:
        return _answer(sock, time.monotonic() + cap)
    with contextlib.suppress(OSError):  # the new server has answered and closed
        sock.sendall(b" " * 100_000_000)
    return _answer(sock, time.monotonic() + cap)


def slowloris(sock: socket.socket, cap: float) -> str:
    """A 1000-byte body at one byte every 0.5 s."""
    sock.sendall(head("/segment", 1000))
    deadline = time.monotonic() + cap
    while time.monotonic() < deadline:
        if select.select([sock], [], [], 0.5)[0]:
            return _answer(sock, deadline)
        try:
            sock.send(b" ")
        except OSError:
            return "reset"
    return "no answer"


def b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


def inputs(reps: int) -> dict[str, tuple[Callable, int, bool]]:
    """label -> (sender, repetitions, slow: waited on up to --slow-cap); the well-formed
    request is cheap and the reference, so it gets 10x the repetitions."""
    rgb = np.zeros((480, 640, 3), np.uint8)
    rgb[200:280, 300:380] = (200, 30, 30)
    small = b64(cv2.imencode(".png", rgb)[1].tobytes())
    huge = b64(cv2.imencode(".png", np.zeros((8000, 8000, 3), np.uint8))[1].tobytes())
    npy = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        npy, {"descr": "<f4", "fortran_order": False, "shape": (2**20, 2**20)}
    )
    frame = {
        "rgb": small, "depth": b64(npy.getvalue()), "K": np.eye(3).tolist(),
        "camera_pose": {"p": [0, 0, 0], "q": [1, 0, 0, 0]},
    }  # fmt: skip
    segment = json.dumps({"rgb": small, "prompt": "red brick"}).encode()
    huge_body = json.dumps({"rgb": huge, "prompt": "red brick"}).encode()
    estimate = json.dumps({"frame": frame}).encode()
    return {
        "well-formed /segment 640x480": (post(segment), 10 * reps, False),
        f"8000x8000 PNG ({len(huge_body) // 1000} kB body)": (post(huge_body), reps, False),
        ".npy header of 2^40 floats": (post(estimate, "/estimate"), reps, False),
        "deep JSON (100k nested lists)": (post(b"[" * 100_000 + b"]" * 100_000), reps, False),
        "cross-origin text/plain /segment": (post(segment, ctype="text/plain"), reps, False),
        "Content-Length: -1, 100 MB sent": (negative_length, 1, True),
        "slowloris body (1 B / 0.5 s)": (slowloris, 1, True),
    }


def measure(server: Server, send: Callable, cap: float) -> tuple[str, float, float]:
    before = server.reset_peak()
    with socket.create_connection(("127.0.0.1", server.port), timeout=cap + 5) as sock:
        t0 = time.perf_counter()
        answer = send(sock, cap)
        elapsed = time.perf_counter() - t0
    time.sleep(0.05)  # let the handler finish what it does after answering
    return answer, elapsed, (server.status("VmHWM") - before) / 1024


def idle_threads(server: Server, n: int = 200) -> tuple[int, str]:
    """Server threads with `n` silent connections open, and what the last one got."""
    socks = []
    for _ in range(n):
        socks.append(socket.create_connection(("127.0.0.1", server.port), timeout=5))
    time.sleep(0.5)
    threads = server.status("Threads")
    last = _answer(socks[-1], time.monotonic() + 0.5)
    for sock in socks:
        sock.close()
    return threads, last


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--old", default="94a9182", help="the commit before the hardening")
    parser.add_argument("--reps", type=int, default=3)
    parser.add_argument("--slow-cap", type=float, default=35.0, help="s to wait for a refusal")
    args = parser.parse_args()
    new_commit = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    with tempfile.TemporaryDirectory(prefix="crux-old-") as tmp:
        old_tree = Path(tmp) / "tree"
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(old_tree), args.old],
            check=True, capture_output=True,
        )  # fmt: skip
        servers = [start(f"old {args.old}", old_tree), start(f"new {new_commit}", ROOT)]
        try:
            run(servers, args)
        finally:
            for s in servers:
                s.proc.terminate()
                s.proc.wait(timeout=10)
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(old_tree)],
                check=True,
            )


def run(servers: list[Server], args: argparse.Namespace) -> None:
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cpus, python "
        f"{platform.python_version()}, load average {os.getloadavg()[0]:.1f}; "
        f"{args.reps} reps (well-formed: {10 * args.reps}, slow inputs: 1), medians"
    )
    names = " | ".join(f"{s.name}: answer, s, peak MB" for s in servers)
    print(f"| input | {names} | time new/old | peak MB new/old |")
    print("|---" * (2 + 3 * len(servers)) + "|")
    for label, (send, reps, slow) in inputs(args.reps).items():
        cap = args.slow_cap if slow else 60.0
        results: dict[str, list[tuple[str, float, float]]] = {s.name: [] for s in servers}
        for _ in range(reps):
            for s in servers:
                results[s.name].append(measure(s, send, cap))
                # the old server goes on with a closed slow request (EOF ends its read):
                # let it finish before the next measurement
                time.sleep(3 if slow else 0.2)
        cells, medians = [], []
        for s in servers:
            answers = sorted({a for a, _, _ in results[s.name]})
            t = statistics.median(r[1] for r in results[s.name])
            mb = statistics.median(r[2] for r in results[s.name])
            medians.append((t, mb))
            shown = f">{cap:.0f}" if "no answer" in answers else f"{t:.3f}"
            cells.append(f"{'/'.join(answers)} | {shown} | {mb:.1f}")
        (t_old, mb_old), (t_new, mb_new) = medians
        # an old server that never answered took longer than the cap: the ratio is a bound
        bound = "<" if "no answer" in cells[0] else ""
        ratio_mb = f"{mb_new / mb_old:.2g}" if mb_old >= 1 else "-"
        print(
            f"| {label} | {' | '.join(cells)} | {bound}{t_new / t_old:.2g} | {ratio_mb} |",
            flush=True,
        )
    threads = [idle_threads(s) for s in servers]
    print(
        "| 200 idle connections: server threads, the 200th's answer | "
        + " | ".join(f"{n} threads | {last} | -" for n, last in threads)
        + " | - | - |"
    )


if __name__ == "__main__":
    main()
