"""The perception service: a Segmenter and a PoseEstimator served as JSON over HTTP.

Perception usually runs on a GPU host (FoundationPose is CUDA-only); the robot side talks to
it through `skills.perception.service.PerceptionClient`. Backends: `classical` (colour +
registration), `sam3` (SAM3 masks from a local model folder, classical registration) and
`foundationpose` (colour masks, FoundationPose when importable). Endpoints:

- `GET /health` -> {"status": "ok", "backend", "segmenter", "estimator"}
- `POST /segment` {"rgb": png, "prompt": str} -> {"masks": [mask, ...]} best first
- `POST /estimate` {"frame", "mask", "mesh", "prior": pose | null} -> estimate

Malformed requests get HTTP 400 with {"error": message}; unknown paths 404; bodies over the
size limit 413; a backend failure 500 with its message. The wire format is in `wire`.
"""

from __future__ import annotations

import json
import logging
import threading
from collections.abc import Callable
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

from skills.perception import wire
from skills.perception.types import PoseEstimator, Segmenter

MAX_BODY_BYTES = 64 * 1024 * 1024
log = logging.getLogger(__name__)


def _classical(model_dir: Path | None) -> tuple[Segmenter, PoseEstimator]:
    from skills.perception.classical import classical_backend

    return classical_backend()


def _foundationpose(model_dir: Path | None) -> tuple[Segmenter, PoseEstimator]:
    from skills.perception.colour_segmentation import ColourSegmenter
    from skills.perception.foundationpose import FoundationPoseEstimator

    return ColourSegmenter(), FoundationPoseEstimator()


def _sam3(model_dir: Path | None) -> tuple[Segmenter, PoseEstimator]:
    """SAM3 masks from the prompt, poses by the classical registration (CPU)."""
    from skills.perception.classical import ClassicalPoseEstimator
    from skills.perception.sam3 import Sam3Segmenter

    if model_dir is None:
        raise RuntimeError("the sam3 backend needs --model DIR (a local SAM3 model folder)")
    try:
        return Sam3Segmenter(model_dir), ClassicalPoseEstimator()
    except (ImportError, OSError, ValueError) as e:
        raise RuntimeError(str(e)) from e


BACKENDS: dict[str, Callable[[Path | None], tuple[Segmenter, PoseEstimator]]] = {
    "classical": _classical,
    "foundationpose": _foundationpose,
    "sam3": _sam3,
}


class RequestError(Exception):
    def __init__(self, status: HTTPStatus, message: str) -> None:
        super().__init__(message)
        self.status = status


class PerceptionService:
    """The request logic, apart from HTTP so that it reads as what the endpoints do."""

    def __init__(self, backend: str, segmenter: Segmenter, estimator: PoseEstimator) -> None:
        self.backend, self.segmenter, self.estimator = backend, segmenter, estimator

    def health(self) -> dict[str, Any]:
        return {
            "status": "ok",
            "backend": self.backend,
            "segmenter": type(self.segmenter).__name__,
            "estimator": type(self.estimator).__name__,
        }

    def segment(self, body: dict[str, Any]) -> dict[str, Any]:
        rgb = wire.decode_png(body.get("rgb"), "rgb", colour=True)
        prompt = body.get("prompt")
        if not isinstance(prompt, str) or not prompt.strip():
            raise wire.WireError("prompt: a non-empty string is required")
        return {"masks": [wire.mask_to_json(m) for m in self.segmenter.segment(rgb, prompt)]}

    def estimate(self, body: dict[str, Any]) -> dict[str, Any]:
        frame = wire.frame_from_json(body.get("frame"), "frame")
        mask = wire.mask_from_json(body.get("mask"), "mask")
        if mask.mask.shape != frame.depth.shape:
            raise wire.WireError(
                f"mask: shape {mask.mask.shape} does not match the frame {frame.depth.shape}"
            )
        mesh = wire.mesh_from_json(body.get("mesh"), "mesh")
        prior = body.get("prior")
        prior_pose = None if prior is None else wire.pose_from_json(prior, "prior")
        return wire.estimate_to_json(self.estimator.estimate(frame, mask, mesh, prior_pose))


class _Handler(BaseHTTPRequestHandler):
    server: PerceptionHTTPServer
    protocol_version = "HTTP/1.1"

    def _send(self, status: HTTPStatus, payload: dict[str, Any]) -> None:
        body = json.dumps(payload).encode()
        self.send_response(status)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def _read_json(self) -> dict[str, Any]:
        try:
            length = int(self.headers.get("Content-Length", ""))
        except ValueError:
            raise RequestError(HTTPStatus.LENGTH_REQUIRED, "Content-Length is required") from None
        if length > MAX_BODY_BYTES:
            raise RequestError(
                HTTPStatus.REQUEST_ENTITY_TOO_LARGE,
                f"body of {length} bytes is over the {MAX_BODY_BYTES} byte limit",
            )
        raw = self.rfile.read(length)
        try:
            body = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise RequestError(HTTPStatus.BAD_REQUEST, f"body is not JSON: {e}") from e
        if not isinstance(body, dict):
            raise RequestError(HTTPStatus.BAD_REQUEST, "body must be a JSON object")
        return body

    def _dispatch(self, call: Callable[[], dict[str, Any]]) -> None:
        try:
            self._send(HTTPStatus.OK, call())
        except RequestError as e:
            self.close_connection = True  # the body may be unread
            self._send(e.status, {"error": str(e)})
        except ValueError as e:  # WireError and the backends' input checks
            self._send(HTTPStatus.BAD_REQUEST, {"error": str(e)})
        except Exception as e:
            log.exception("perception backend failed")
            self._send(HTTPStatus.INTERNAL_SERVER_ERROR, {"error": f"{type(e).__name__}: {e}"})

    def do_GET(self) -> None:  # noqa: N802 (http.server's naming)
        if self.path == "/health":
            self._dispatch(self.server.service.health)
        else:
            self._send(HTTPStatus.NOT_FOUND, {"error": f"no endpoint GET {self.path}"})

    def do_POST(self) -> None:  # noqa: N802
        routes = {
            "/segment": self.server.service.segment,
            "/estimate": self.server.service.estimate,
        }
        route = routes.get(self.path)
        if route is None:
            self.close_connection = True  # the body is left unread
            self._send(HTTPStatus.NOT_FOUND, {"error": f"no endpoint POST {self.path}"})
            return
        self._dispatch(lambda: route(self._read_json()))

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
        log.info("%s %s", self.address_string(), format % args)


class PerceptionHTTPServer(ThreadingHTTPServer):
    daemon_threads = True

    def __init__(self, service: PerceptionService, host: str, port: int) -> None:
        super().__init__((host, port), _Handler)
        self.service = service

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host}:{port}"


def make_server(
    backend: str, host: str = "127.0.0.1", port: int = 0, model_dir: Path | None = None
) -> PerceptionHTTPServer:
    """A server for a named backend; port 0 picks a free port (see `.url`); `model_dir` is
    the local model folder of a backend with weights (sam3)."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {sorted(BACKENDS)}")
    segmenter, estimator = BACKENDS[backend](model_dir)
    return PerceptionHTTPServer(PerceptionService(backend, segmenter, estimator), host, port)


def serve_in_thread(server: PerceptionHTTPServer) -> threading.Thread:
    thread = threading.Thread(target=server.serve_forever, name="perception-http", daemon=True)
    thread.start()
    return thread
