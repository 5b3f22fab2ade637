"""The viewer's HTTP server: the page, its script and style, the trace as JSON, run files.

Stdlib `ThreadingHTTPServer` bound to 127.0.0.1 only. Replay and live are the same server:
the page polls `/api/trace?since=TICK` and the trace file is read afresh on each request
(SQLite WAL lets it read while a run appends). It serves one run, or two to compare (`run`
0 or 1 in the query picks one; 0 when absent). Routes:

    /                       the comparison (two runs), the campaign (an evaluation run
                            folder: static/campaign.html) or the replay (static/index.html)
    /replay?run&trial&tick&node   the replay of one trial, opened at a tick and node
    /static/NAME            the pages' scripts and style (static/)
    /api/trace?run&trial&since  crux.viewer.data.payload as JSON
    /api/campaign?run       crux.viewer.campaign.campaign as JSON (evaluation folders)
    /api/compare            crux.viewer.campaign.compare of the two runs as JSON
    /run/RELPATH?run        an image or video in the run folder (wrist frames, a trial's
                            video, with byte ranges: the page seeks in it), nothing outside it
    /api/debug              GET: crux.debugger.Debugger.state (a live run with one); POST
                            {"action": "step"|"continue"|"add"|"remove", "path"}: its command

A request whose Host is not this server's (127.0.0.1 or localhost, with its port) is answered
400: a page on another site that rebinds its DNS name to 127.0.0.1 would otherwise read the
trace. Query parameters are checked (integers within SQLite's range), also 400. A POST must
also be same-origin: `Content-Type: application/json` (which a cross-site form cannot send
without a preflight, and OPTIONS is not served), and `Origin` / `Sec-Fetch-Site`, when sent,
this server's; otherwise 403.
"""

from __future__ import annotations

import json
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import TYPE_CHECKING
from urllib.parse import parse_qs, urlparse, urlsplit

from crux.viewer.campaign import NotComparable, campaign, compare, is_run
from crux.viewer.data import payload

if TYPE_CHECKING:  # crux view reads traces without the runner and compiler
    from crux.debugger import Debugger

STATIC = Path(__file__).with_name("static")
TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".json": "application/json",
    ".png": "image/png",
    ".jpg": "image/jpeg",
    ".jpeg": "image/jpeg",
    ".mp4": "video/mp4",
}
RUN_SUFFIXES = (".png", ".jpg", ".jpeg", ".mp4")  # what /run/ serves from the run folder
HOST_NAMES = ("127.0.0.1", "localhost")
SQLITE_INTS = range(-(2**63), 2**63)  # what a query parameter can bind to
MAX_BODY = 4096  # bytes of a POST body


class QueryError(ValueError):
    """A query parameter the API does not accept (HTTP 400)."""


def int_arg(args: dict[str, list[str]], name: str) -> int | None:
    """The one decimal integer given as `name`, None when absent; it must fit SQLite's 64-bit
    integers (a larger one raised OverflowError in the query and dropped the connection)."""
    values = args.get(name)
    if values is None:
        return None
    digits = values[0].removeprefix("-")
    if len(values) > 1 or len(digits) > 19 or not (digits.isascii() and digits.isdigit()):
        raise QueryError(f"{name} must be one integer of at most 19 digits, got {values!r}")
    value = int(values[0])
    if value not in SQLITE_INTS:
        raise QueryError(f"{name} must fit in 64 bits, got {values[0]}")
    return value


def byte_range(header: str | None, size: int) -> range | None:
    """The bytes a `Range: bytes=FIRST-[LAST]` or `bytes=-SUFFIX` header asks for (a video
    element seeks with them); None: the whole file (no header, or one this does not parse,
    which HTTP lets a server ignore); an empty range: none of it lies in the file (416)."""
    unit, _, spec = (header or "").partition("=")
    first, dash, last = spec.strip().partition("-")
    if unit.strip() != "bytes" or not dash or not (first + last).isdigit():
        return None
    if not first:  # the last N bytes
        return range(max(0, size - int(last)), size)
    stop = size if not last else min(size, int(last) + 1)
    return range(int(first), stop) if int(first) < stop else range(0)


def resolve_trace(run: Path) -> Path:
    """A run folder (its trace.sqlite) or a trace file itself."""
    return run / "trace.sqlite" if run.is_dir() else run


class ViewerServer(ThreadingHTTPServer):
    """Serves one run (a trace file or a run folder), or two with `other` (the comparison);
    `live` tells the page to keep polling for new ticks; `debugger` (a live run's) answers
    /api/debug."""

    daemon_threads = True
    # server_close() must not wait on request threads: a browser's kept-alive connection
    # would hold the shutdown until the browser lets go
    block_on_close = False

    def __init__(
        self, trace: Path, *, port: int = 0, live: bool = False, other: Path | None = None
    ) -> None:
        self.traces = [resolve_trace(p).resolve() for p in (trace, *([other] if other else []))]
        self.trace = self.traces[0]
        self.run_dir = self.trace.parent
        self.live = live
        self.debugger: Debugger | None = None
        super().__init__(("127.0.0.1", port), _Handler)

    def page(self) -> str:
        """What `/` shows: the comparison, the campaign of an evaluation, or the replay."""
        if len(self.traces) > 1:
            return "compare.html"
        return "campaign.html" if is_run(self.run_dir) else "index.html"

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        assert isinstance(host, str)  # an AF_INET server's address is (host, port)
        return f"http://{host}:{port}/"

    def start(self) -> threading.Thread:
        """Serve on a daemon thread (for `crux run --live` and tests); `shutdown()` stops it."""
        thread = threading.Thread(target=self.serve_forever, name="crux-viewer", daemon=True)
        thread.start()
        return thread


class _Handler(BaseHTTPRequestHandler):
    server: ViewerServer

    def log_message(self, format: str, *args: object) -> None:  # noqa: A002 (stdlib name)
        """Quiet: a polling page would print a line every half second."""

    def _host_is_ours(self) -> bool:
        """The Host header names this server: 127.0.0.1 or localhost, at its port."""
        try:
            host = urlsplit("//" + self.headers.get("Host", ""))
            port = host.port or 80
        except ValueError:  # a port that is not a number
            return False
        return host.hostname in HOST_NAMES and port == self.server.server_address[1]

    def do_POST(self) -> None:  # noqa: N802 (stdlib name)
        if not self._host_is_ours():
            self.send_error(HTTPStatus.BAD_REQUEST, "Host must be 127.0.0.1 or localhost:PORT")
            return
        port = self.server.server_address[1]
        origins = {f"http://{name}:{port}" for name in HOST_NAMES}
        origin, site = self.headers.get("Origin"), self.headers.get("Sec-Fetch-Site")
        json_body = self.headers.get_content_type() == "application/json"
        if not json_body or origin not in (None, *origins) or site not in (None, "same-origin"):
            self.send_error(HTTPStatus.FORBIDDEN, "same-origin JSON requests only")
            return
        debugger = self.server.debugger
        if urlparse(self.path).path != "/api/debug" or debugger is None:
            self.send_error(HTTPStatus.NOT_FOUND)
            return
        try:
            size = int(self.headers.get("Content-Length", "0"))
            if not 0 < size <= MAX_BODY:
                raise ValueError(f"a body of 1 to {MAX_BODY} bytes, got {size}")
            body = json.loads(self.rfile.read(size))
            if not isinstance(body, dict):
                raise ValueError("the body must be a JSON object")
            path = body.get("path")
            self._json(
                debugger.command(str(body.get("action")), path if isinstance(path, str) else None)
            )
        except ValueError as e:  # JSONDecodeError is one
            self.send_error(HTTPStatus.BAD_REQUEST, "bad debug command", str(e))

    def do_GET(self) -> None:  # noqa: N802 (stdlib name)
        if not self._host_is_ours():
            self.send_error(HTTPStatus.BAD_REQUEST, "Host must be 127.0.0.1 or localhost:PORT")
            return
        url = urlparse(self.path)
        args = parse_qs(url.query)
        try:
            run = int_arg(args, "run") or 0
            if run not in range(len(self.server.traces)):
                raise QueryError(f"run must be 0 to {len(self.server.traces) - 1}, got {run}")
        except QueryError as e:  # the message goes in the body: the status line is not escaped
            self.send_error(HTTPStatus.BAD_REQUEST, "bad query parameter", str(e))
            return
        trace = self.server.traces[run]
        if url.path == "/":
            self._file(STATIC / self.server.page())
        elif url.path == "/replay":
            self._file(STATIC / "index.html")
        elif url.path.startswith("/static/"):
            self._file(STATIC / url.path.removeprefix("/static/"), root=STATIC)
        elif url.path == "/api/trace":
            self._trace(trace, args)
        elif url.path == "/api/campaign" and is_run(trace.parent):
            self._json(campaign(trace.parent))
        elif url.path == "/api/compare" and len(self.server.traces) > 1:
            try:
                self._json(compare(*(campaign(t.parent) for t in self.server.traces)))
            except NotComparable as e:
                self.send_error(HTTPStatus.CONFLICT, "runs not comparable", str(e))
        elif url.path == "/api/debug" and self.server.debugger is not None:
            self._json(self.server.debugger.state())
        elif url.path.startswith("/run/"):
            target = trace.parent / url.path.removeprefix("/run/")
            if target.suffix.lower() in RUN_SUFFIXES:
                self._file(target, root=trace.parent)
            else:
                self.send_error(HTTPStatus.NOT_FOUND)
        else:
            self.send_error(HTTPStatus.NOT_FOUND)

    def _trace(self, trace: Path, args: dict[str, list[str]]) -> None:
        try:
            trial, since = int_arg(args, "trial"), int_arg(args, "since")
        except QueryError as e:
            self.send_error(HTTPStatus.BAD_REQUEST, "bad query parameter", str(e))
            return
        data = payload(trace, trial, -1 if since is None else since)
        data["live"] = self.server.live
        self._json(data)

    def _json(self, data: dict) -> None:
        self._send(json.dumps(data, allow_nan=False, default=str).encode(), TYPES[".json"])

    def _file(self, path: Path, root: Path | None = None) -> None:
        path = path.resolve()
        if root is not None and not path.is_relative_to(root.resolve()):
            self.send_error(HTTPStatus.NOT_FOUND)
            return
        if not path.is_file() or path.suffix not in TYPES:
            self.send_error(HTTPStatus.NOT_FOUND)
            return
        body = path.read_bytes()
        wanted = byte_range(self.headers.get("Range"), len(body))
        if wanted is None:
            self._send(body, TYPES[path.suffix])
        elif not wanted:
            self.send_response(HTTPStatus.REQUESTED_RANGE_NOT_SATISFIABLE)
            self.send_header("Content-Range", f"bytes */{len(body)}")
            self.send_header("Content-Length", "0")
            self.end_headers()
        else:
            first, last = wanted.start, wanted.stop - 1
            part = f"bytes {first}-{last}/{len(body)}"
            self._send(body[first : last + 1], TYPES[path.suffix], HTTPStatus.PARTIAL_CONTENT, part)

    def _send(
        self,
        body: bytes,
        content_type: str,
        status: HTTPStatus = HTTPStatus.OK,
        content_range: str | None = None,
    ) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Accept-Ranges", "bytes")
        if content_range is not None:
            self.send_header("Content-Range", content_range)
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)
