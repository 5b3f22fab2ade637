"""The perception service: a Segmenter and a PoseEstimator served as JSON over HTTP.

Perception usually runs on a GPU host (FoundationPose is CUDA-only); the robot side talks to
it through `skills.perception.service.PerceptionClient`. Which backends it serves, and how
each is built, is `skills.perception.registry`'s table. Endpoints:

- `GET /health` -> {"status": "ok", "backend", "segmenter", "estimator"}
- `POST /segment` {"rgb": png, "prompt": str} -> {"masks": [mask, ...]} best first
- `POST /estimate` {"frame", "mask", "mesh", "prior": pose | null} -> estimate

Errors are JSON {"error": message}: 400 malformed, 401 no or a wrong token, 403 a browser
request from a web page, 404 unknown path, 408 a request slower than `Limits.request_timeout_s`,
411 no Content-Length, 413 a body, image or array over its bound, 415 not application/json,
503 all `Limits.max_connections` busy, 500 a backend failure. Every input is bounded before it
is read or decoded (docs/skills.md, "The perception service"). The wire format is in `wire`.
"""

from __future__ import annotations

import hmac
import io
import ipaddress
import json
import logging
import math
import socket
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

from typing_extensions import Buffer

from skills.perception import wire
from skills.perception.registry import serve_backend
from skills.perception.types import PoseEstimator, Segmenter

MAX_PROMPT_CHARS = 1000
MIN_TOKEN_CHARS = 16
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Limits:
    """What one client may hold: the body's bytes, the time to send a request, and (for all
    clients together) the connections served at once; each connection is a thread and its
    request's memory (a few times the body), so the cap bounds both."""

    max_body_bytes: int = 64 * 1024 * 1024
    request_timeout_s: float = 30.0  # request line, headers and body together
    max_connections: int = 8


class RequestError(Exception):
    def __init__(self, status: HTTPStatus, message: str) -> None:
        super().__init__(message)
        self.status = status


def is_loopback(address: str) -> bool:
    try:
        return ipaddress.ip_address(address).is_loopback
    except ValueError:
        return False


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
        if len(prompt) > MAX_PROMPT_CHARS:
            raise wire.WireTooLarge(f"prompt: over {MAX_PROMPT_CHARS} characters")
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


class _DeadlineReader(io.RawIOBase):
    """The socket's reads, each bounded by what is left of the request's deadline: a client
    that trickles bytes (slowloris) is cut off at the deadline, not kept alive by every byte
    as a per-read socket timeout would."""

    def __init__(self, sock: socket.socket) -> None:
        super().__init__()
        self.sock = sock
        self.deadline = math.inf

    def readable(self) -> bool:
        return True

    def readinto(self, buffer: Buffer) -> int:
        left = self.deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError("the request took too long to arrive")
        self.sock.settimeout(left)
        return self.sock.recv_into(buffer)


class _Handler(BaseHTTPRequestHandler):
    server: PerceptionHTTPServer
    protocol_version = "HTTP/1.1"

    def setup(self) -> None:
        super().setup()
        self.rfile.close()
        self._reader = _DeadlineReader(self.connection)
        self.rfile = io.BufferedReader(self._reader)

    def handle_one_request(self) -> None:
        """One deadline per request; an idle kept-alive connection also ends at it."""
        self._reader.deadline = time.monotonic() + self.server.limits.request_timeout_s
        super().handle_one_request()

    def send_response(self, code: int, message: str | None = None) -> None:
        # writes get the whole timeout, not what the last read left of the deadline
        self.connection.settimeout(self.server.limits.request_timeout_s)
        super().send_response(code, message)

    def _send(self, status: HTTPStatus, payload: dict[str, Any]) -> None:
        body = json.dumps(payload).encode()
        self.send_response(status)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        if status == HTTPStatus.UNAUTHORIZED:
            self.send_header("WWW-Authenticate", "Bearer")
        self.end_headers()
        self.wfile.write(body)

    def _check_caller(self) -> None:
        """No page is served here, so a request from a web page is another site's (a
        cross-origin form or fetch, DNS rebinding): browsers mark those with Origin (every
        POST) or Sec-Fetch-Site. Then the token, when the server has one."""
        site = self.headers.get("Sec-Fetch-Site")
        if "Origin" in self.headers or site not in (None, "none"):
            raise RequestError(
                HTTPStatus.FORBIDDEN, "requests from web pages (Origin, Sec-Fetch-Site) are refused"
            )
        token = self.server.token
        if token is None:
            return
        scheme, _, given = self.headers.get("Authorization", "").partition(" ")
        if scheme.lower() != "bearer" or not hmac.compare_digest(
            given.strip().encode(), token.encode()
        ):
            raise RequestError(
                HTTPStatus.UNAUTHORIZED, "this service needs 'Authorization: Bearer TOKEN'"
            )

    def _read_body(self) -> bytes:
        if "Transfer-Encoding" in self.headers:
            raise RequestError(
                HTTPStatus.LENGTH_REQUIRED, "Transfer-Encoding is not accepted; send Content-Length"
            )
        lengths = self.headers.get_all("Content-Length", [])
        if not lengths:
            raise RequestError(HTTPStatus.LENGTH_REQUIRED, "Content-Length is required")
        text = lengths[0].strip()
        if len(lengths) > 1 or not (text.isascii() and text.isdigit()):
            raise RequestError(
                HTTPStatus.BAD_REQUEST,
                f"Content-Length must be one non-negative integer, got {', '.join(lengths)!r}",
            )
        length, limit = int(text), self.server.limits.max_body_bytes
        if length > limit:
            raise RequestError(
                HTTPStatus.REQUEST_ENTITY_TOO_LARGE,
                f"body of {length} bytes is over the {limit} byte limit",
            )
        try:
            raw = self.rfile.read(length)
        except TimeoutError:
            raise RequestError(
                HTTPStatus.REQUEST_TIMEOUT,
                f"the body did not arrive within {self.server.limits.request_timeout_s:g} s",
            ) from None
        if len(raw) < length:
            raise RequestError(
                HTTPStatus.BAD_REQUEST, f"body ended after {len(raw)} of {length} bytes"
            )
        return raw

    def _read_json(self) -> dict[str, Any]:
        if self.headers.get_content_type() != "application/json":  # text/plain when absent
            raise RequestError(
                HTTPStatus.UNSUPPORTED_MEDIA_TYPE, "Content-Type must be application/json"
            )
        raw = self._read_body()
        try:
            body = json.loads(raw)
        except RecursionError:
            raise RequestError(HTTPStatus.BAD_REQUEST, "body is nested too deeply") from None
        except ValueError as e:  # JSONDecodeError, UnicodeDecodeError, over-long integers
            raise RequestError(HTTPStatus.BAD_REQUEST, f"body is not JSON: {e}") from e
        if not isinstance(body, dict):
            raise RequestError(HTTPStatus.BAD_REQUEST, "body must be a JSON object")
        return body

    def _dispatch(self, routes: dict[str, Callable[[], dict[str, Any]]]) -> None:
        try:
            self._check_caller()
            route = routes.get(self.path)
            if route is None:
                raise RequestError(HTTPStatus.NOT_FOUND, f"no endpoint {self.command} {self.path}")
            self._send(HTTPStatus.OK, route())
        except RequestError as e:
            self.close_connection = True  # the body may be unread
            self._send(e.status, {"error": str(e)})
        except wire.WireTooLarge as e:
            self._send(HTTPStatus.REQUEST_ENTITY_TOO_LARGE, {"error": str(e)})
        except ValueError as e:  # WireError and the backends' input checks
            self._send(HTTPStatus.BAD_REQUEST, {"error": str(e)})
        except Exception as e:
            log.exception("perception backend failed")
            self._send(HTTPStatus.INTERNAL_SERVER_ERROR, {"error": f"{type(e).__name__}: {e}"})

    def do_GET(self) -> None:  # noqa: N802 (http.server's naming)
        self._dispatch({"/health": self.server.service.health})

    def do_POST(self) -> None:  # noqa: N802
        service = self.server.service
        self._dispatch(
            {
                "/segment": lambda: service.segment(self._read_json()),
                "/estimate": lambda: service.estimate(self._read_json()),
            }
        )

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
        log.info("%s %s", self.address_string(), format % args)


class PerceptionHTTPServer(ThreadingHTTPServer):
    """At most `limits.max_connections` connections at once, each a daemon thread; the next
    one is answered 503 at once. Binding beyond loopback needs a `token`."""

    daemon_threads = True
    # the stdlib's 5: a burst of connections past it waits 1 s for the SYN to be resent
    request_queue_size = 64

    def __init__(
        self,
        service: PerceptionService,
        host: str,
        port: int,
        *,
        token: str | None = None,
        limits: Limits = Limits(),  # noqa: B008 (frozen)
    ) -> None:
        if token is not None and len(token) < MIN_TOKEN_CHARS:
            raise ValueError(f"the token must have at least {MIN_TOKEN_CHARS} characters")
        self.service, self.token, self.limits = service, token, limits
        self._slots = threading.BoundedSemaphore(limits.max_connections)
        super().__init__((host, port), _Handler, bind_and_activate=False)
        try:
            self.server_bind()
            bound = self.server_address[0]
            assert isinstance(bound, str)  # an AF_INET server's address is (host, port)
            if token is None and not is_loopback(bound):
                raise ValueError(
                    f"refusing to serve on {host} ({bound}) without a token: "
                    f"anyone who can reach it could use it; set --token or ${wire.TOKEN_ENV}"
                )
            self.server_activate()
        except BaseException:
            self.server_close()
            raise

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        assert isinstance(host, str)  # an AF_INET server's address is (host, port)
        return f"http://{host}:{port}"

    def process_request(self, request: Any, client_address: Any) -> None:
        if not self._slots.acquire(blocking=False):
            log.warning(
                "%s: refused, all %d connections busy",
                client_address[0],
                self.limits.max_connections,
            )
            self._refuse_busy(request)
            self.shutdown_request(request)
            return
        try:
            super().process_request(request, client_address)
        except BaseException:
            self._slots.release()
            raise

    def process_request_thread(self, request: Any, client_address: Any) -> None:
        try:
            super().process_request_thread(request, client_address)
        finally:
            self._slots.release()

    def _refuse_busy(self, request: socket.socket) -> None:
        """A 503 written on the accepting thread, before anything is read: no thread for it."""
        body = json.dumps({"error": "the service is busy; try again"}).encode()
        head = (
            "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\n"
            f"Content-Length: {len(body)}\r\nRetry-After: 1\r\nConnection: close\r\n\r\n"
        )
        try:
            request.settimeout(1.0)
            request.sendall(head.encode() + body)
        except OSError:
            pass

    def handle_error(self, request: Any, client_address: Any) -> None:
        """A client that went away mid-request is one log line, not a stderr traceback."""
        error = sys.exc_info()[1]
        if isinstance(error, OSError):
            log.info("%s: connection ended: %s", client_address[0], error)
        else:
            log.exception("request from %s failed", client_address[0])


def make_server(
    backend: str,
    host: str = "127.0.0.1",
    port: int = 0,
    model_dir: Path | None = None,
    *,
    token: str | None = None,
    limits: Limits = Limits(),  # noqa: B008 (frozen)
) -> PerceptionHTTPServer:
    """A server for a named backend; port 0 picks a free port (see `.url`); `model_dir` is
    the local model folder of a backend with weights (sam3); `token` the bearer token that
    every request must carry (required beyond loopback)."""
    segmenter, estimator = serve_backend(backend, model_dir)
    service = PerceptionService(backend, segmenter, estimator)
    return PerceptionHTTPServer(service, host, port, token=token, limits=limits)


def serve_in_thread(server: PerceptionHTTPServer) -> threading.Thread:
    thread = threading.Thread(target=server.serve_forever, name="perception-http", daemon=True)
    thread.start()
    return thread
