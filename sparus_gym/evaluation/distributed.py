"""Ray as the backend that spreads work over a machine's cores or a cluster (``pip install "sparus-gym[ray]"``).

Every task runs a function of this package on a Ray worker, which imports the package installed on
its own node: a cluster's nodes need the same version of sparus-gym, and :func:`connect` checks that
on every node before any work is sent. Results come back to the driver through Ray's object store.
"""

from __future__ import annotations

import socket
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from sparus_gym import __version__

__all__ = ["ClusterError", "connect", "node_versions", "ray_imap"]


class ClusterError(ConnectionError, ValueError):
    """A Ray cluster that cannot be reached or joined, with the address and the reason.

    A ValueError too, so that the command line reports it in one line, as other bad arguments."""


def _ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise ImportError('the ray backend needs Ray: pip install -c constraints.txt "sparus-gym[ray]"') from exc
    return ray


def _node_version() -> str:
    from sparus_gym import __version__ as version

    return version


def _check_reachable(address: str) -> None:
    """Fail at once where nothing listens at ``HOST:PORT``: Ray itself retries for minutes."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        return  # auto, or a form Ray resolves itself
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=10).close()
    except OSError as exc:
        raise ClusterError(f"no Ray cluster at {address}: cannot connect to {host}:{port} "
                           f"({exc.strerror or exc})") from exc


def node_versions(ray: Any) -> dict[str, str]:
    """The sparus-gym version the workers of each alive node import, by node id.

    One probe pinned to every node: an unpinned one lands on a single node and says nothing of the others.
    """
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    probe = ray.remote(num_cpus=0)(_node_version)
    nodes = [n["NodeID"] for n in ray.nodes() if n["Alive"]]
    refs = [probe.options(scheduling_strategy=NodeAffinitySchedulingStrategy(node, soft=False)).remote()
            for node in nodes]
    return dict(zip(nodes, ray.get(refs), strict=True))


def connect(address: str | None = None) -> Any:
    """Start a local Ray with this machine's CPUs (``address`` None) or connect to the cluster at
    ``address`` (``auto``, ``HOST:PORT`` or ``ray://HOST:10001``); the ``ray`` module.

    An address nobody answers at, or a cluster that refuses this process (Ray's token authentication
    without the token here), is a :class:`ClusterError`; a node whose workers import another version
    of sparus-gym (or none) is an ImportError naming the node and both versions.
    """
    ray = _ray()
    if not ray.is_initialized():
        if address is not None:
            _check_reachable(address)
        try:
            ray.init(address=address, include_dashboard=False, log_to_driver=False, configure_logging=False)
        except ConnectionError as exc:  # ray.exceptions.AuthenticationError is one
            raise ClusterError(f"cannot join the Ray cluster at {address or 'this machine'}: {exc}") from exc
    try:
        versions = node_versions(ray)
    except ray.exceptions.RayTaskError as exc:
        raise ImportError(f"the Ray workers cannot import sparus_gym: install sparus-gym {__version__} on every "
                          f"node ({exc.cause!r})") from exc
    wrong = {node: v for node, v in versions.items() if v != __version__}
    if wrong:
        nodes = ", ".join(f"node {node[:12]} runs {v}" for node, v in wrong.items())
        raise ImportError(f"the Ray workers of {len(wrong)} of {len(versions)} nodes run another sparus-gym "
                          f"({nodes}), this process {__version__}: install the same version on every node")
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
