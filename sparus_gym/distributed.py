"""Ray as the backend that spreads work over a machine's cores or a cluster (``pip install "sparus-gym[ray]"``).

Every task runs a function of this package on a Ray worker, which imports the package installed on
its own node: a cluster's nodes need the same version of sparus-gym, and :func:`connect` checks that
before any work is sent. Results come back to the driver through Ray's object store.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any

from . import __version__

__all__ = ["connect", "ray_imap"]


def _ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise ImportError('the ray backend needs Ray: pip install -c constraints.txt "sparus-gym[ray]"') from exc
    return ray


def _node_version() -> str:
    from sparus_gym import __version__ as version

    return version


def connect(address: str | None = None) -> Any:
    """Start a local Ray with this machine's CPUs (``address`` None) or connect to the cluster at
    ``address`` (``auto``, ``HOST:PORT`` or ``ray://HOST:10001``); the ``ray`` module.

    A worker whose node has another version of sparus-gym (or none) is an error naming both.
    """
    ray = _ray()
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        theirs = ray.get(ray.remote(num_cpus=0)(_node_version).remote())
    except ray.exceptions.RayTaskError as exc:
        raise ImportError(f"the Ray workers cannot import sparus_gym: install sparus-gym {__version__} on every "
                          f"node ({exc.cause!r})") from exc
    if theirs != __version__:
        raise ImportError(f"the Ray workers run sparus-gym {theirs}, this process {__version__}: install the same "
                          "version on every node")
    return ray


def ray_imap(fn: Callable[[Any], Any], jobs: Sequence[Any], address: str | None = None, cpus: float = 1.0
             ) -> Iterator[Any]:
    """``fn(job)`` for every job as Ray tasks of ``cpus`` CPUs each; results as they complete (in no
    fixed order: callers sort them). Stopped early (Ctrl-C), the tasks still queued are cancelled."""
    ray = connect(address)
    task = ray.remote(num_cpus=cpus, max_retries=0)(fn)
    pending = [task.remote(job) for job in jobs]
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
