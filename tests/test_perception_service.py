"""The perception service on loopback: real HTTP server (thread and `serve` subprocess), client."""

from __future__ import annotations

import http.client
import json
import socket
import subprocess
import sys
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import perception_scene as ps
import pytest

from skills.perception import wire
from skills.perception.classical import ClassicalPoseEstimator
from skills.perception.colour_segmentation import ColourSegmenter
from skills.perception.service import PerceptionClient, PerceptionServiceError
from skills.perception.service_server import PerceptionHTTPServer, make_server, serve_in_thread
from skills.perception.types import PoseEstimator, Segmenter


@pytest.fixture(scope="module")
def server() -> Iterator[PerceptionHTTPServer]:
    srv = make_server("classical", "127.0.0.1", 0)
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
    conn.request(method, path, body=body, headers=headers or {})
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
    got, payload = _raw(server, "POST", path, body, {"Content-Type": "application/json"})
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
    status, payload = _raw(server, "POST", "/segment", b"{}", {"Content-Length": str(10**9)})
    assert status == 413 and "limit" in payload["error"]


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


def test_serve_command_with_an_unavailable_backend_exits_2_saying_why() -> None:
    done = subprocess.run(
        [sys.executable, "-c", "from crux.cli import app; app()",
         "perception", "serve", "--backend", "foundationpose", "--port", "0"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == 2
    assert "FoundationPose" in done.stderr and "listening" not in done.stdout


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
