"""`crux perception`: serve segmentation and pose estimation over HTTP (usually on a GPU host)."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Annotated

import typer

from skills.perception.registry import BACKENDS, SERVED

app = typer.Typer(no_args_is_help=True, add_completion=False, help=__doc__)


def _backend_help() -> str:
    """The --backend help: each served backend of the registry, what it is and needs."""
    rows = (
        f"{name}: {BACKENDS[name].summary}"
        + (f" (needs {BACKENDS[name].needs})" if BACKENDS[name].needs else "")
        for name in SERVED
    )
    return "segmenter + pose estimator to serve; " + "; ".join(rows)


def _served(name: str) -> str:
    """The --backend choices are the registry's served backends."""
    if name not in SERVED:
        raise typer.BadParameter(f"{name!r} is not one of {', '.join(SERVED)}")
    return name


@app.callback()
def main() -> None:
    """Perception service commands."""


@app.command()
def serve(
    backend: Annotated[
        str,
        typer.Option(
            metavar="|".join(SERVED),
            callback=_served,
            autocompletion=lambda: list(SERVED),
            help=_backend_help(),
        ),
    ] = "classical",
    host: Annotated[str, typer.Option(help="address to listen on")] = "127.0.0.1",
    port: Annotated[
        int, typer.Option(min=0, max=65535, help="TCP port; 0 picks a free one")
    ] = 8765,
    model: Annotated[
        Path | None, typer.Option(help="local model folder (sam3: Sam3Model + tokenizer)")
    ] = None,
    token: Annotated[
        str | None,
        typer.Option(
            envvar="CRUX_PERCEPTION_TOKEN",  # wire.TOKEN_ENV (importing wire loads cv2)
            show_envvar=True,
            help="bearer token every request must carry; required for a --host beyond "
            "loopback (prefer the environment variable: options show in `ps`)",
        ),
    ] = None,
    max_connections: Annotated[
        int, typer.Option(min=1, help="connections served at once; more are answered 503")
    ] = 8,
    request_timeout: Annotated[
        float, typer.Option(min=0.1, help="seconds a client has to send a whole request")
    ] = 30.0,
) -> None:
    """Serve /health, /segment and /estimate until interrupted."""
    from skills.perception.service_server import Limits, make_server

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
    limits = Limits(max_connections=max_connections, request_timeout_s=request_timeout)
    try:
        server = make_server(backend, host, port, model, token=token or None, limits=limits)
    except (RuntimeError, ValueError, OSError) as e:
        # a backend that cannot run here says what it needs; no token beyond loopback; the
        # address is taken or not this host's
        typer.echo(f"error: {e}", err=True)
        raise typer.Exit(2) from e
    # Printed (and flushed) so that a parent process can read the port it got.
    typer.echo(f"perception service ({backend}) listening on {server.url}")
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
