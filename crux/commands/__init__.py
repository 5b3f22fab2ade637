"""Sub-commands of the `crux` CLI, one module each; `crux/cli.py` mounts them."""
