"""The viewer's HTTP server: the page, its script and style, the trace as JSON, run files.

Stdlib `ThreadingHTTPServer` bound to 127.0.0.1 only. Replay and live are the same server:
the page polls `/api/trace?since=TICK` and the trace file is read afresh on each request
(SQLite WAL lets it read while a run appends). Routes:

    /                       the page (static/index.html)
    /static/NAME            its script and style (static/)
    /api/trace?trial&since  crux.viewer.data.payload as JSON
    /run/RELPATH            an image in the run folder (wrist frames), nothing outside it
"""

from __future__ import annotations

import json
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, urlparse

from crux.viewer.data import payload

STATIC = Path(__file__).with_name("static")
TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".json": "application/json",
    ".png": "image/png",
    ".jpg": "image/jpeg",
    ".jpeg": "image/jpeg",
}
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")


def resolve_trace(run: Path) -> Path:
    """A run folder (its trace.sqlite) or a trace file itself."""
    return run / "trace.sqlite" if run.is_dir() else run


class ViewerServer(ThreadingHTTPServer):
    """Serves one trace; `live` tells the page to keep polling for new ticks."""

    daemon_threads = True
    # server_close() must not wait on request threads: a browser's kept-alive connection
    # would hold the shutdown until the browser lets go
    block_on_close = False

    def __init__(self, trace: Path, *, port: int = 0, live: bool = False) -> None:
        self.trace = trace.resolve()
        self.run_dir = self.trace.parent
        self.live = live
        super().__init__(("127.0.0.1", port), _Handler)

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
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

    def do_GET(self) -> None:  # noqa: N802 (stdlib name)
        url = urlparse(self.path)
        if url.path == "/":
            self._file(STATIC / "index.html")
        elif url.path.startswith("/static/"):
            self._file(STATIC / url.path.removeprefix("/static/"), root=STATIC)
        elif url.path == "/api/trace":
            self._json(url.query)
        elif url.path.startswith("/run/"):
            target = self.server.run_dir / url.path.removeprefix("/run/")
            if target.suffix.lower() in IMAGE_SUFFIXES:
                self._file(target, root=self.server.run_dir)
            else:
                self.send_error(HTTPStatus.NOT_FOUND)
        else:
            self.send_error(HTTPStatus.NOT_FOUND)

    def _json(self, query: str) -> None:
        args = parse_qs(query)
        try:
            trial = int(args["trial"][0]) if "trial" in args else None
            since = int(args.get("since", ["-1"])[0])
        except ValueError:
            self.send_error(HTTPStatus.BAD_REQUEST, "trial and since are integers")
            return
        data = payload(self.server.trace, trial, since)
        data["live"] = self.server.live
        self._send(json.dumps(data, allow_nan=False, default=str).encode(), TYPES[".json"])

    def _file(self, path: Path, root: Path | None = None) -> None:
        path = path.resolve()
        if root is not None and not path.is_relative_to(root.resolve()):
            self.send_error(HTTPStatus.NOT_FOUND)
            return
        if not path.is_file() or path.suffix not in TYPES:
            self.send_error(HTTPStatus.NOT_FOUND)
            return
        self._send(path.read_bytes(), TYPES[path.suffix])

    def _send(self, body: bytes, content_type: str) -> None:
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)
