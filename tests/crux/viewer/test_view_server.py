"""The viewer's HTTP side on loopback: `crux view` prints a working URL, the JSON API pages by
tick for live polling, and nothing outside the run folder or the page's files is served."""

from __future__ import annotations

import http.client
import json
import signal
import subprocess
import sys
import urllib.error
import urllib.request
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from behaviours.context import RunContext
from crux.compiler import compile_tree
from crux.runner import Runner
from crux.trace import TraceWriter, read_table
from crux.viewer.server import STATIC, ViewerServer

CRUX = str(Path(sys.executable).with_name("crux"))
TREE = """\
tree: short
root:
  sequence:
    name: job
    children:
      - running: {name: work, ticks: 5}
      - fail: {name: stop, reason: "gripper empty"}
"""


@pytest.fixture(scope="module")
def trace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("run")
    (folder / "tree.yaml").write_text(TREE)
    (folder / "secret.txt").write_text("not for the page")
    (folder / "inside.png").write_bytes(b"\x89PNG inside")
    (folder.parent / "outside.png").write_bytes(b"\x89PNG outside")
    runner = Runner(compile_tree(folder / "tree.yaml", context=RunContext()))
    writer = TraceWriter(folder / "trace.sqlite", runner, meta={"tree": "short"})
    runner.on_tick = writer.record
    runner.run()
    writer.close()
    return writer.path


@pytest.fixture(scope="module")
def server(trace: Path) -> Iterator[ViewerServer]:
    s = ViewerServer(trace)
    s.start()
    yield s
    s.shutdown()
    s.server_close()


def get(url: str) -> tuple[int, bytes]:
    try:
        with urllib.request.urlopen(url, timeout=10) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as err:
        return err.code, b""


def test_api_pages_by_tick_and_names_the_failure(server: ViewerServer, trace: Path) -> None:
    status, body = get(server.url + "api/trace")
    assert status == 200
    whole = json.loads(body)
    assert whole["meta"]["tree"] == "short" and whole["live"] is False
    assert [n["path"] for n in whole["nodes"]] == ["job", "job/work", "job/stop"]
    assert len(whole["ticks"]) == len(read_table(trace, "ticks")) == 6  # 5 RUNNING, then fail
    assert whole["failures"] == [
        {"path": "job/stop", "reason": "gripper empty", "tick": 5, "tree_time": 5 / 15}
    ]
    _, body = get(server.url + "api/trace?since=3")
    later = json.loads(body)
    assert [t["tick"] for t in later["ticks"]] == [4, 5]
    assert all(c["tick"] > 3 for c in later["status_changes"])
    assert get(server.url + "api/trace?since=x")[0] == 400


@pytest.mark.parametrize(
    "query",
    [
        "since=99999999999999999999999",  # fits no SQLite integer: dropped the connection
        "trial=-9223372036854775809",
        "since=" + "9" * 5000,  # past int()'s digit limit
        "since=1_0",
        "since=%EF%BC%91",  # a full-width digit, which int() accepts
        "since=1&since=2",
    ],
)
def test_query_parameters_out_of_range_are_400(
    server: ViewerServer, query: str, capfd: pytest.CaptureFixture[str]
) -> None:
    assert get(server.url + "api/trace?" + query)[0] == 400
    assert "Traceback" not in capfd.readouterr().err
    assert get(server.url + "api/trace?since=9223372036854775807")[0] == 200  # the largest


def _get_with_host(server: ViewerServer, host: str | None) -> int:
    conn = http.client.HTTPConnection(*server.server_address[:2], timeout=10)
    conn.putrequest("GET", "/api/trace", skip_host=True)
    if host is not None:
        conn.putheader("Host", host)
    conn.endheaders()
    status = conn.getresponse().status
    conn.close()
    return status


def test_only_this_servers_host_names_are_served(server: ViewerServer) -> None:
    """A page whose DNS name rebinds to 127.0.0.1 sends its own name as Host: refused."""
    port = server.server_address[1]
    assert _get_with_host(server, f"127.0.0.1:{port}") == 200
    assert _get_with_host(server, f"LOCALHOST:{port}") == 200
    for host in (f"evil.example:{port}", "127.0.0.1", "127.0.0.1:1", "127.0.0.1:x", "", None):
        assert _get_with_host(server, host) == 400, host


def test_only_the_page_and_run_images_are_served(server: ViewerServer) -> None:
    status, page = get(server.url)
    assert status == 200 and b"/static/viewer.js" in page
    assert get(server.url + "static/viewer.js")[0] == 200
    assert get(server.url + "static/../server.py")[0] == 404
    assert get(server.url + "run/secret.txt")[0] == 404  # in the run folder, not an image
    assert get(server.url + "run/inside.png") == (200, b"\x89PNG inside")
    assert get(server.url + "run/../outside.png")[0] == 404  # an image, but outside the run
    assert get(server.url + "run/trace.sqlite")[0] == 404


def test_every_page_names_its_icon_so_the_browser_asks_no_favicon() -> None:
    # else the browser's /favicon.ico gets the 404 above: a console error on every page
    pages = sorted(STATIC.glob("*.html"))
    assert [p.name for p in pages if '<link rel="icon" href="data:,">' not in p.read_text()] == []


def ranged(url: str, header: str) -> tuple[int, str | None, bytes]:
    request = urllib.request.Request(url, headers={"Range": header})
    try:
        with urllib.request.urlopen(request, timeout=10) as r:
            return r.status, r.headers.get("Content-Range"), r.read()
    except urllib.error.HTTPError as err:
        return err.code, err.headers.get("Content-Range"), b""


def test_run_files_are_served_in_byte_ranges(server: ViewerServer) -> None:
    """What a video element seeks with: a part, the tail, past the end (416), a header this
    server does not parse (the whole file)."""
    url = server.url + "run/inside.png"  # b"\x89PNG inside": 11 bytes
    assert ranged(url, "bytes=1-3") == (206, "bytes 1-3/11", b"PNG")
    assert ranged(url, "bytes=5-") == (206, "bytes 5-10/11", b"inside")
    assert ranged(url, "bytes=-4") == (206, "bytes 7-10/11", b"side")
    assert ranged(url, "bytes=4-99") == (206, "bytes 4-10/11", b" inside")
    assert ranged(url, "bytes=11-")[:2] == (416, "bytes */11")
    assert ranged(url, "bytes=1-2,4-5") == (200, None, b"\x89PNG inside")


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a non-interactive shell's `crux view &`


@pytest.mark.parametrize(
    ("signum", "inherit"),
    [(signal.SIGINT, _ignore_sigint), (signal.SIGTERM, None)],
    ids=["sigint-ignored-at-start", "sigterm"],
)
def test_crux_view_prints_the_url_and_serves_until_stopped(
    trace: Path, signum: int, inherit: Callable[[], None] | None
) -> None:
    # Started with SIGINT ignored, Python raises no KeyboardInterrupt: the old `crux view`
    # served on after Ctrl-C whenever the suite itself ran as a background job.
    proc = subprocess.Popen(
        [CRUX, "view", str(trace.parent)], stdout=subprocess.PIPE, text=True, preexec_fn=inherit
    )
    try:
        assert proc.stdout is not None
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:")
        status, body = get(url + "api/trace")
        assert status == 200 and json.loads(body)["failures"][0]["path"] == "job/stop"
        proc.send_signal(signum)
        assert proc.wait(timeout=30) == 0  # a bound on hanging; it takes ~1 s
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_crux_view_of_a_missing_run_exits_2(trace: Path) -> None:
    missing = subprocess.run([CRUX, "view", str(trace.parent / "nope")], capture_output=True)
    assert missing.returncode == 2
