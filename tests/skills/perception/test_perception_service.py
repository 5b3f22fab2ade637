"""The perception service on loopback: real HTTP server (thread and `serve` subprocess), client.

The hostile-client tests talk raw sockets with timeouts and bounded loops: a server that
fails to refuse makes them fail by timing out, never hang."""

from __future__ import annotations

import base64
import http.client
import io
import json
import os
import select
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

import cv2
import numpy as np
import perception_scene as ps
import pytest

from skills.perception import wire
from skills.perception.classical import ClassicalPoseEstimator
from skills.perception.colour_segmentation import ColourSegmenter
from skills.perception.service import PerceptionClient, PerceptionServiceError
from skills.perception.service_server import (
    Limits,
    PerceptionHTTPServer,
    make_server,
    serve_in_thread,
)
from skills.perception.types import PoseEstimator, Segmenter

JSON = {"Content-Type": "application/json"}
TOKEN = "a-test-token-of-some-length"


@pytest.fixture(scope="module")
def server() -> Iterator[PerceptionHTTPServer]:
    srv = make_server("classical", "127.0.0.1", 0)
    serve_in_thread(srv)
    yield srv
    srv.shutdown()
    srv.server_close()


@pytest.fixture(scope="module")
def strict() -> Iterator[PerceptionHTTPServer]:
    """Short deadline, two connections, a token: for the slow and crowding clients."""
    srv = make_server(
        "classical", token=TOKEN, limits=Limits(request_timeout_s=1.0, max_connections=2)
    )
    serve_in_thread(srv)
    yield srv
    srv.shutdown()
    srv.server_close()


@pytest.fixture(scope="module")
def view() -> ps.View:
    return ps.FineViewScene(ps.brick(), ps.peg()).random_view(5)


def _raw(
    srv: PerceptionHTTPServer,
    method: str,
    path: str,
    body: bytes | None = None,
    headers: dict[str, str] | None = None,
) -> tuple[int, dict]:
    host, port = srv.server_address[:2]
    conn = http.client.HTTPConnection(host, port, timeout=10)
    conn.request(method, path, body=body, headers=JSON if headers is None else headers)
    resp = conn.getresponse()
    payload = json.loads(resp.read())
    conn.close()
    return resp.status, payload


def test_client_implements_both_protocols(server: PerceptionHTTPServer) -> None:
    client = PerceptionClient(server.url)
    assert isinstance(client, Segmenter) and isinstance(client, PoseEstimator)
    assert client.health() == {
        "status": "ok",
        "backend": "classical",
        "segmenter": "ColourSegmenter",
        "estimator": "ClassicalPoseEstimator",
    }


def test_remote_results_equal_in_process_results(
    server: PerceptionHTTPServer, view: ps.View
) -> None:
    """PNG and .npy are lossless and the estimator is deterministic: the wire changes nothing."""
    client = PerceptionClient(server.url)
    obj = ps.brick()
    local_masks = ColourSegmenter().segment(view.frame.rgb, obj.prompt)
    remote_masks = client.segment(view.frame.rgb, obj.prompt)
    assert len(remote_masks) == len(local_masks) >= 1
    for a, b in zip(remote_masks, local_masks, strict=True):
        assert np.array_equal(a.mask, b.mask) and a.bbox == b.bbox and a.score == b.score
        assert a.label == obj.prompt
    remote = client.estimate(view.frame, remote_masks[0], obj.mesh)
    local = ClassicalPoseEstimator().estimate(view.frame, local_masks[0], obj.mesh)
    assert np.allclose(remote.pose.p, local.pose.p, atol=1e-12)
    assert np.allclose(remote.pose.q, local.pose.q, atol=1e-12)
    assert remote.iou == local.iou and remote.accepted and remote.residual == local.residual
    assert ps.within(ps.pose_error(remote.pose, view.truth, obj.symmetries))
    with_prior = client.estimate(view.frame, remote_masks[0], obj.mesh, prior=remote.pose)
    assert with_prior.pose.distance(remote.pose)[0] < 0.5e-3


def test_concurrent_clients_get_the_same_answer(
    server: PerceptionHTTPServer, view: ps.View
) -> None:
    """Requests are served in threads that share one estimator and its mesh cache."""
    client = PerceptionClient(server.url)
    obj = ps.brick()
    mask = client.segment(view.frame.rgb, obj.prompt)[0]
    with ThreadPoolExecutor(max_workers=3) as pool:
        results = list(pool.map(lambda _: client.estimate(view.frame, mask, obj.mesh), range(3)))
    for r in results[1:]:
        assert np.array_equal(r.pose.p, results[0].pose.p) and r.iou == results[0].iou


@pytest.mark.parametrize(
    ("path", "body", "status", "needle"),
    [
        ("/segment", b"{not json", 400, "not JSON"),
        ("/segment", b"[1, 2]", 400, "JSON object"),
        ("/segment", json.dumps({"prompt": "red"}).encode(), 400, "rgb"),
        ("/segment", json.dumps({"rgb": "%%%", "prompt": "red"}).encode(), 400, "base64"),
        ("/estimate", json.dumps({"frame": {}}).encode(), 400, "frame: missing field 'rgb'"),
        ("/nowhere", b"{}", 404, "no endpoint POST /nowhere"),
    ],
)
def test_bad_requests_get_4xx_with_a_message(
    server: PerceptionHTTPServer, path: str, body: bytes, status: int, needle: str
) -> None:
    got, payload = _raw(server, "POST", path, body)
    assert got == status
    assert needle in payload["error"]


def test_backend_input_errors_reach_the_client(server: PerceptionHTTPServer, view: ps.View) -> None:
    client = PerceptionClient(server.url)
    with pytest.raises(PerceptionServiceError, match="no colour in prompt") as err:
        client.segment(view.frame.rgb, "a brick")
    assert err.value.status == 400
    mask = client.segment(view.frame.rgb, "red brick")[0]
    small = wire.mask_to_json(mask)
    small["mask"] = wire.encode_png(mask.mask[:100, :100])
    body = {
        "frame": wire.frame_to_json(view.frame),
        "mask": small,
        "mesh": wire.mesh_to_json(ps.brick().mesh),
        "prior": None,
    }
    status, payload = _raw(server, "POST", "/estimate", json.dumps(body).encode())
    assert status == 400 and "does not match the frame" in payload["error"]
    body["mask"] = wire.mask_to_json(mask)
    body["mesh"]["faces"] = wire.encode_npy(np.array([[0, 1, 99999]]))
    status, payload = _raw(server, "POST", "/estimate", json.dumps(body).encode())
    assert status == 400 and "faces index vertices" in payload["error"]


def test_oversized_body_is_refused(server: PerceptionHTTPServer) -> None:
    status, payload = _raw(server, "POST", "/segment", b"{}", {**JSON, "Content-Length": "1e9"})
    assert status == 400 and "non-negative integer" in payload["error"]
    status, payload = _raw(server, "POST", "/segment", b"{}", {**JSON, "Content-Length": "10" * 5})
    assert status == 413 and "limit" in payload["error"]


def _connect(srv: PerceptionHTTPServer, timeout: float = 5.0) -> socket.socket:
    return socket.create_connection(srv.server_address[:2], timeout=timeout)


def _reply(sock: socket.socket) -> tuple[int, dict]:
    """Reads until the server closes: a server that keeps waiting fails the test by timeout."""
    data = b""
    while chunk := sock.recv(65536):
        data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    return int(head.split(b" ", 2)[1]), json.loads(body)


def _post_head(path: str, length: str, extra: str = "") -> bytes:
    return (
        f"POST {path} HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
        f"Content-Length: {length}\r\n{extra}\r\n"
    ).encode()


@pytest.mark.parametrize(
    ("length", "extra", "status", "needle"),
    [
        ("-1", "", 400, "non-negative integer"),  # read to EOF, past the cap, before
        ("+2", "", 400, "non-negative integer"),
        ("2", "Content-Length: 2\r\n", 400, "one non-negative integer"),
        ("2", "Transfer-Encoding: chunked\r\n", 411, "Transfer-Encoding"),
    ],
)
def test_content_length_must_be_one_plain_number(
    server: PerceptionHTTPServer, length: str, extra: str, status: int, needle: str
) -> None:
    with _connect(server) as sock:  # the body is sent and the socket left open
        sock.sendall(_post_head("/segment", length, extra) + b"{}" + b" " * 100_000)
        got, payload = _reply(sock)
    assert got == status and needle in payload["error"]


def test_a_truncated_body_is_400(server: PerceptionHTTPServer) -> None:
    with _connect(server) as sock:
        sock.sendall(_post_head("/segment", "100") + b'{"prompt": ')
        sock.shutdown(socket.SHUT_WR)
        got, payload = _reply(sock)
    assert got == 400 and "after 11 of 100 bytes" in payload["error"]


def _auth(extra: str = "") -> str:
    return f"Authorization: Bearer {TOKEN}\r\n{extra}"


def test_a_trickled_body_gets_408_at_the_deadline(strict: PerceptionHTTPServer) -> None:
    """A byte every 0.2 s would reset a per-read timeout forever; the deadline is 1 s total."""
    with _connect(strict) as sock:
        start = time.monotonic()
        sock.sendall(_post_head("/segment", "1000", _auth()))
        with pytest.raises(OSError):  # the server closes: a send fails, or the loop ends
            for _ in range(25):  # 5 s at most
                sock.sendall(b" ")
                time.sleep(0.2)
            raise AssertionError("the body was still being accepted after 5 s")
        got, payload = _reply(sock)
    assert got == 408 and "did not arrive within 1 s" in payload["error"]
    assert time.monotonic() - start < 3


def test_trickled_headers_are_cut_at_the_deadline(strict: PerceptionHTTPServer) -> None:
    with _connect(strict) as sock:
        start = time.monotonic()
        sock.sendall(b"GET /health HTTP/1.1\r\n")
        closed = False
        for i in range(25):  # 5 s at most: one header line every 0.2 s, never the blank line
            try:
                sock.sendall(f"X-{i}: 1\r\n".encode())
            except OSError:
                closed = True
                break
            time.sleep(0.2)
        closed = closed or sock.recv(1) == b""
    assert closed and time.monotonic() - start < 3


def _hold_both_slots(srv: PerceptionHTTPServer) -> list[socket.socket]:
    """Two silent connections that the server took (no 503 waiting on them): they hold its
    two slots until the deadline. Retried while a previous test's slot is still in release."""
    for _ in range(20):
        idle = [_connect(srv) for _ in range(2)]
        time.sleep(0.1)
        if not select.select(idle, [], [], 0)[0]:
            return idle
        for sock in idle:
            sock.close()
        time.sleep(0.1)
    raise AssertionError("the server did not take two connections within 4 s")


def test_connections_beyond_the_cap_get_503_and_threads_stay_bounded(
    strict: PerceptionHTTPServer,
) -> None:
    threads = threading.active_count()
    idle = _hold_both_slots(strict)
    try:
        replies = []
        for _ in range(10):  # one after another: a burst past the listen backlog waits 1 s
            with _connect(strict) as sock:
                replies.append(_reply(sock))
        assert [status for status, _ in replies] == [503] * 10
        assert "busy" in replies[0][1]["error"]
        assert threading.active_count() <= threads + 2
    finally:
        for sock in idle:
            sock.close()
    # the slots come back when the idle ones are cut (1 s)
    assert _health_when_free(PerceptionClient(strict.url, timeout=5, token=TOKEN)) == "ok"


def _health_when_free(client: PerceptionClient) -> str:
    """`health()` once one of the strict server's two slots is free again: a connection just
    closed holds its slot until the server's handler has let it go (under load, a moment)."""
    for _ in range(30):
        try:
            return str(client.health()["status"])
        except PerceptionServiceError as e:
            assert e.status == 503
            time.sleep(0.1)
    raise AssertionError("the slots did not come back within 3 s")


def test_the_token_is_required_when_set(
    strict: PerceptionHTTPServer, monkeypatch: pytest.MonkeyPatch
) -> None:
    for headers in ({}, {"Authorization": "Bearer wrong-token-wrong-token"}):
        host, port = strict.server_address[:2]
        conn = http.client.HTTPConnection(host, port, timeout=5)
        conn.request("GET", "/health", headers=headers)
        resp = conn.getresponse()
        assert resp.status == 401 and resp.getheader("WWW-Authenticate") == "Bearer"
        assert "Bearer" in json.loads(resp.read())["error"]
        conn.close()
    assert _health_when_free(PerceptionClient(strict.url, timeout=5, token=TOKEN)) == "ok"
    monkeypatch.setenv(wire.TOKEN_ENV, TOKEN)
    assert _health_when_free(PerceptionClient(strict.url, timeout=5)) == "ok"


def test_serving_beyond_loopback_needs_a_long_token() -> None:
    with pytest.raises(ValueError, match="without a token"):
        make_server("classical", "0.0.0.0", 0)  # bound, refused before it listens
    with pytest.raises(ValueError, match="at least 16 characters"):
        make_server("classical", "127.0.0.1", 0, token="short")


@pytest.mark.parametrize(
    ("headers", "status", "needle"),
    [
        ({"Content-Type": "text/plain"}, 415, "application/json"),  # a form's simple POST
        ({}, 415, "application/json"),
        ({**JSON, "Origin": "http://evil.example"}, 403, "web pages"),
        ({**JSON, "Sec-Fetch-Site": "cross-site"}, 403, "web pages"),
        ({**JSON, "Sec-Fetch-Site": "same-origin"}, 403, "web pages"),  # DNS rebinding
    ],
)
def test_requests_from_web_pages_are_refused(
    server: PerceptionHTTPServer, headers: dict[str, str], status: int, needle: str
) -> None:
    body = json.dumps({"rgb": wire.encode_png(np.zeros((4, 4, 3), np.uint8)), "prompt": "red"})
    got, payload = _raw(server, "POST", "/segment", body.encode(), headers)
    assert got == status and needle in payload["error"]


def test_a_browser_may_open_health_itself(server: PerceptionHTTPServer) -> None:
    status, _ = _raw(server, "GET", "/health", headers={"Sec-Fetch-Site": "none"})
    assert status == 200


def _png_b64(image: np.ndarray) -> str:
    ok, buf = cv2.imencode(".png", image)
    assert ok
    return base64.b64encode(buf.tobytes()).decode("ascii")


def test_a_huge_png_is_refused_from_its_header(server: PerceptionHTTPServer) -> None:
    """5000 x 5000 zeros are ~25 kB of PNG; decoded as colour they were 75 MB and seconds."""
    big = _png_b64(np.zeros((5000, 5000), np.uint8))
    assert len(big) < 100_000
    start = time.monotonic()
    status, payload = _raw(
        server, "POST", "/segment", json.dumps({"rgb": big, "prompt": "red"}).encode()
    )
    assert status == 413 and "5000 x 5000 image is over the" in payload["error"]
    assert time.monotonic() - start < 1.0
    ok, jpeg = cv2.imencode(".jpg", np.zeros((8, 8, 3), np.uint8))
    body = {"rgb": base64.b64encode(jpeg.tobytes()).decode(), "prompt": "red"}
    status, payload = _raw(server, "POST", "/segment", json.dumps(body).encode())
    assert ok and status == 400 and "rgb: not a PNG image" in payload["error"]


def _npy_header_only(shape: tuple[int, ...], descr: str = "<f4") -> str:
    buf = io.BytesIO()
    header = {"descr": descr, "fortran_order": False, "shape": shape}
    np.lib.format.write_array_header_1_0(buf, header)
    return base64.b64encode(buf.getvalue()).decode("ascii")


@pytest.mark.parametrize(
    ("depth", "status", "needle"),
    [
        (_npy_header_only((2**20, 2**20)), 413, "element limit"),  # 2^40 floats, no data
        (_npy_header_only((480, 640)), 400, "(1228800 bytes), 0 bytes follow"),
        (_npy_header_only((2, 2), "|O"), 400, "numeric array expected"),
        (base64.b64encode(b"\x93NUMPY\x07\x00").decode(), 400, "not a .npy array"),
    ],
)
def test_npy_headers_are_checked_before_allocating(
    server: PerceptionHTTPServer, view: ps.View, depth: str, status: int, needle: str
) -> None:
    frame = wire.frame_to_json(view.frame)
    frame["depth"] = depth
    got, payload = _raw(server, "POST", "/estimate", json.dumps({"frame": frame}).encode())
    assert got == status and needle in payload["error"]


def test_deeply_nested_json_is_400(server: PerceptionHTTPServer) -> None:
    body = b"[" * 100_000 + b"]" * 100_000
    status, payload = _raw(server, "POST", "/segment", body)
    assert status == 400 and "nested too deeply" in payload["error"]
    status, payload = _raw(server, "POST", "/segment", b'{"prompt": ' + b"9" * 5000 + b"}")
    assert status == 400 and "not JSON" in payload["error"]


def test_a_long_prompt_is_413(server: PerceptionHTTPServer) -> None:
    body = {"rgb": wire.encode_png(np.zeros((4, 4, 3), np.uint8)), "prompt": "red " * 1000}
    status, payload = _raw(server, "POST", "/segment", json.dumps(body).encode())
    assert status == 413 and "prompt" in payload["error"]


def test_unreachable_service_is_an_error_with_status_0() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # bound, not listening: connections are refused
        with pytest.raises(PerceptionServiceError, match="cannot reach") as err:
            PerceptionClient(f"http://127.0.0.1:{port}", timeout=2).health()
    assert err.value.status == 0


def test_foundationpose_backend_says_what_to_install() -> None:
    with pytest.raises(RuntimeError, match="NVlabs/FoundationPose.*PYTHONPATH"):
        make_server("foundationpose", "127.0.0.1", 0)
    with pytest.raises(ValueError, match="unknown backend"):
        make_server("magic", "127.0.0.1", 0)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--backend", "foundationpose"], "FoundationPose"),
        (["--host", "0.0.0.0"], "without a token"),
    ],
)
def test_serve_command_that_cannot_serve_exits_2_saying_why(args: list[str], needle: str) -> None:
    done = subprocess.run(
        [sys.executable, "-c", "from crux.cli import app; app()",
         "perception", "serve", *args, "--port", "0"],
        capture_output=True, text=True, timeout=60,
        env={k: v for k, v in os.environ.items() if k != wire.TOKEN_ENV},
    )  # fmt: skip
    assert done.returncode == 2
    assert needle in done.stderr and "listening" not in done.stdout


def test_serve_command_runs_the_service_in_a_subprocess(view: ps.View) -> None:
    """`crux perception serve` as a process: the port it prints answers health and segment."""
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "from crux.cli import app; app()",
            "perception",
            "serve",
            "--backend",
            "classical",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
        ],  # fmt: skip
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        assert "listening on http://127.0.0.1:" in line, (line, proc.stderr.read())
        client = PerceptionClient(line.rsplit(" ", 1)[1].strip(), timeout=20)
        assert client.health()["backend"] == "classical"
        assert client.segment(view.frame.rgb, "red lego brick")[0].area > 1000
    finally:
        proc.terminate()
        proc.wait(timeout=10)
