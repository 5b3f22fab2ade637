"""Where trials, episodes and sweep stages run: this process, spawned local worker
processes, or a Ray cluster (`--ray ADDRESS`); `pool()` picks one for the CLI's
`--workers` / `--ray`, and every command uses it the same way.

Local workers are spawned, not forked: each builds its own MuJoCo model and GL context.
On Ray each job is a task of one CPU, run in the folder the command was started in (the
project and the output folders must be at the same path on every node: a shared file
system), with this process's rendering backend. Ray 2.61 turns token authentication on for
every cluster: the client needs the cluster's token, from `RAY_AUTH_TOKEN`, the file
`RAY_AUTH_TOKEN_PATH` names, or `~/.ray/auth_token` (docs/results.md, "Ray clusters"). A
refused or unreachable cluster is a `ClusterError` with Ray's own explanation, which the
commands print and exit 2 on, never a traceback.
"""

from __future__ import annotations

import multiprocessing
import os
import socket
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from types import ModuleType
from typing import Any, TypeVar

T = TypeVar("T")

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
    host, _, port = address.rpartition(":")
    try:  # Ray itself retries an unreachable head for minutes before it gives up
        socket.create_connection((host, int(port)), timeout=10).close()
    except ValueError:
        raise ClusterError(f"--ray {address!r}: expected HOST:PORT of the cluster's head") from None
    except OSError as err:
        raise ClusterError(f"no Ray cluster at {address}: {err.strerror or err}") from None
    env = {k: os.environ[k] for k in FORWARDED if k in os.environ}
    try:
        ray.init(address=address, runtime_env={"env_vars": env}, log_to_driver=False,
                 configure_logging=False)  # fmt: skip
    except ray.exceptions.AuthenticationError as err:
        raise ClusterError(f"the Ray cluster at {address} refused this client: {err}") from None
    except (ConnectionError, TimeoutError) as err:
        raise ClusterError(f"no Ray cluster at {address}: {err}") from None
    return ray


class InProcess(Executor):
    """Runs each job when it is submitted (one worker, no extra process)."""

    def submit(self, fn: Callable[..., T], /, *args: Any, **kwargs: Any) -> Future[T]:
        future: Future[T] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as err:  # reported through the future, like a pool's
            future.set_exception(err)
        return future


def _in_folder(cwd: str, fn: Callable[..., T], args: tuple[Any, ...]) -> T:
    """`fn(*args)` in `cwd`: a Ray worker starts in its session folder, not the project."""
    if os.getcwd() != cwd:
        os.chdir(cwd)
    return fn(*args)


class RayPool(Executor):
    """Submits to a Ray cluster; ObjectRef.future() gives the concurrent.futures view."""

    def __init__(self, address: str) -> None:
        self._ray = connect(address)
        self._task = self._ray.remote(num_cpus=1, max_retries=0)(_in_folder)
        self._cwd = os.getcwd()

    def submit(self, fn: Callable[..., T], /, *args: Any, **kwargs: Any) -> Future[T]:
        assert not kwargs, "Ray jobs take positional arguments"
        return self._task.remote(self._cwd, fn, args).future()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._ray.shutdown()

    def capacity(self) -> int:
        return max(1, int(self._ray.cluster_resources().get("CPU", 1)))


@contextmanager
def pool(workers: int, ray_address: str | None) -> Iterator[tuple[Executor, int]]:
    """(executor, jobs to keep in flight) for `--workers K` / `--ray ADDRESS`; on Ray,
    `--workers` above 1 caps the jobs in flight, else the cluster's CPUs do."""
    if ray_address:
        ray = RayPool(ray_address)
        try:
            yield ray, workers if workers > 1 else ray.capacity()
        finally:
            ray.shutdown()
    elif workers <= 1:
        yield InProcess(), 1
    else:
        spawn = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(workers, mp_context=spawn) as local:
            yield local, workers


def as_finished(
    jobs: Executor, fn: Callable[[Any], T], items: Iterable[Any], inflight: int
) -> Iterator[T]:
    """`fn(item)` for each item, yielded as each finishes, with at most `inflight` submitted
    at once: a 10 000-trial evaluation holds `inflight` pending jobs, not 10 000."""
    todo = iter(items)
    flying: set[Future[T]] = set()
    while True:
        for item in todo:
            flying.add(jobs.submit(fn, item))
            if len(flying) >= inflight:
                break
        if not flying:
            return
        finished, flying = wait(flying, return_when=FIRST_COMPLETED)
        for future in finished:
            yield future.result()
