"""`crux view RUN`: serve the trace viewer for a recorded run on loopback until Ctrl-C."""

from __future__ import annotations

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
    typer.echo(server.url)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
