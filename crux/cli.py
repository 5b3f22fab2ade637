"""The `crux` command line."""

import typer

app = typer.Typer(no_args_is_help=True, add_completion=False, help=__doc__)


@app.callback()
def main() -> None:
    """Crux: behaviour-tree task executive for contact-rich manipulation."""
