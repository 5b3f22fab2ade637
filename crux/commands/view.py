"""`crux view RUN`: serve the trace viewer for a recorded run on loopback until Ctrl-C."""

from __future__ import annotations

import signal
import threading
from pathlib import Path
from typing import Annotated

import typer

from crux.viewer.server import ViewerServer, resolve_trace


def view(
    run: Annotated[Path, typer.Argument(help="run folder (runs/<id>/) or its trace.sqlite")],
    port: Annotated[int, typer.Option(min=0, max=65535, help="port; 0 picks a free one")] = 0,
) -> None:
    """Serve the run's trace viewer on 127.0.0.1 and print its URL."""
    trace = resolve_trace(run)
    if not trace.is_file():
        typer.echo(f"{run}: no trace.sqlite there", err=True)
        raise typer.Exit(2)
    server = ViewerServer(trace, port=port)
    _stop_on_signals(server)
    typer.echo(server.url)
    try:
        server.serve_forever()
    finally:
        server.server_close()


def _stop_on_signals(server: ViewerServer) -> None:
    """SIGINT and SIGTERM end `serve_forever`. Set here rather than left to Python's
    KeyboardInterrupt: a background job of a non-interactive shell (`crux view RUN &`, a test
    suite run with `&`) inherits SIGINT ignored, and Python then installs no handler at all."""

    def stop(_signum: int, _frame: object) -> None:
        # shutdown() waits for the serve loop, which runs on this (the main) thread
        threading.Thread(target=server.shutdown, name="crux-view-stop", daemon=True).start()

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, stop)
