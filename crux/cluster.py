"""Connecting to a Ray cluster for `--ray ADDRESS`: the one place that calls `ray.init`.

Ray 2.61 turns token authentication on for every cluster: the client needs the cluster's
token, from `RAY_AUTH_TOKEN`, the file `RAY_AUTH_TOKEN_PATH` names, or `~/.ray/auth_token`
(docs/results.md, "Ray clusters"). A refused or unreachable cluster is a `ClusterError`
with Ray's own explanation, which the commands print and exit 2 on, never a traceback.
"""

from __future__ import annotations

import os
from types import ModuleType

# Forwarded to the cluster's workers: they render as this process does.
FORWARDED = ("MUJOCO_GL", "PYOPENGL_PLATFORM")


class ClusterError(Exception):
    """The cluster could not be used: not installed, unreachable, or refused this client."""


def connect(address: str) -> ModuleType:
    """`ray`, initialised against the cluster at `address` (host:port of its head)."""
    try:
        import ray  # the optional extra: crux[ray]
    except ImportError:
        raise ClusterError("--ray needs Ray: pip install -e '.[ray]'") from None
    env = {k: os.environ[k] for k in FORWARDED if k in os.environ}
    try:
        ray.init(address=address, runtime_env={"env_vars": env}, log_to_driver=False,
                 configure_logging=False)  # fmt: skip
    except ray.exceptions.AuthenticationError as err:
        raise ClusterError(f"the Ray cluster at {address} refused this client: {err}") from None
    except (ConnectionError, TimeoutError) as err:
        raise ClusterError(f"no Ray cluster at {address}: {err}") from None
    return ray
