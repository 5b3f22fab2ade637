"""`crux perception`: serve segmentation and pose estimation over HTTP (usually on a GPU host)."""

from __future__ import annotations

import logging
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(no_args_is_help=True, add_completion=False, help=__doc__)


class Backend(StrEnum):
    classical = "classical"
    foundationpose = "foundationpose"
    sam3 = "sam3"


@app.callback()
def main() -> None:
    """Perception service commands."""


@app.command()
def serve(
    backend: Annotated[
        Backend, typer.Option(help="segmenter + pose estimator to serve")
    ] = Backend.classical,
    host: Annotated[str, typer.Option(help="address to listen on")] = "127.0.0.1",
    port: Annotated[
        int, typer.Option(min=0, max=65535, help="TCP port; 0 picks a free one")
    ] = 8765,
    model: Annotated[
        Path | None, typer.Option(help="local model folder (sam3: Sam3Model + tokenizer)")
    ] = None,
) -> None:
    """Serve /health, /segment and /estimate until interrupted."""
    from skills.perception.service_server import make_server

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
    try:
        server = make_server(backend.value, host, port, model)
    except RuntimeError as e:  # a backend that cannot run here says what it needs
        typer.echo(f"error: {e}", err=True)
        raise typer.Exit(2) from e
    # Printed (and flushed) so that a parent process can read the port it got.
    typer.echo(f"perception service ({backend.value}) listening on {server.url}")
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
