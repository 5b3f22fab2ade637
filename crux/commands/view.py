"""`crux view RUN [RUN_B]`: serve the viewer for a recorded run (its replay, or the campaign
page of an evaluation) or the comparison of two evaluations, on loopback until Ctrl-C."""

from __future__ import annotations

import signal
import threading
from pathlib import Path
from typing import Annotated

import typer

from crux.viewer.campaign import NotARun, NotComparable, campaign, compare, is_run
from crux.viewer.server import ViewerServer, resolve_trace


def view(
    run: Annotated[Path, typer.Argument(help="run folder (runs/<id>/) or its trace.sqlite")],
    other: Annotated[
        Path | None, typer.Argument(help="a second evaluation run folder: compare the two")
    ] = None,
    port: Annotated[int, typer.Option(min=0, max=65535, help="port; 0 picks a free one")] = 0,
) -> None:
    """Serve the run's viewer on 127.0.0.1 and print its URL: the campaign of an evaluation,
    the replay of a single run, or (two evaluations) their comparison."""
    if other is not None:
        try:
            compare(campaign(run), campaign(other))
        except (NotARun, NotComparable) as e:
            typer.echo(str(e), err=True)
            raise typer.Exit(2) from None
    elif not (is_run(run) or resolve_trace(run).is_file()):
        typer.echo(f"{run}: no trace.sqlite or evaluation results there", err=True)
        raise typer.Exit(2)
    server = ViewerServer(run, port=port, other=other)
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
