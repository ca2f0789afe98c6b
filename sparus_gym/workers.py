"""Starting worker processes that a Ctrl-C in the terminal does not reach: the main process alone
handles it, stops them and exits with one line (SB3's env workers, the evaluation's pool)."""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from multiprocessing import resource_tracker

__all__ = ["ignore_ctrl_c", "starting_workers", "worker_init"]

# POSIX: a child inherits the starting thread's signal mask. Windows has no masks: there a worker
# ignores Ctrl-C from its first line of Python on, and one in the moments before reaches it.
_MASKS = hasattr(signal, "pthread_sigmask")


@contextmanager
def starting_workers(start_method: str) -> Iterator[None]:
    """Start worker processes inside: they start with SIGINT blocked (a child inherits the mask of the
    thread that starts it, across exec), so that a Ctrl-C does nothing to them before
    :func:`ignore_ctrl_c`. A SIGINT or SIGTERM reaching this process meanwhile is held until every
    worker has started, then delivered: raised in the middle, it could leave a worker started but not
    yet known, which nobody would stop."""
    if _MASKS and start_method != "fork":
        # Started with the first worker otherwise, the resource tracker would unblock SIGINT here
        # before that worker starts.
        resource_tracker.ensure_running()
    held: list[int] = []
    # Handlers can only be set in the main thread; elsewhere the main thread takes the signal anyway.
    here = threading.current_thread() is threading.main_thread()
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)} if here else {}
    for s, handler in previous.items():
        if handler is not None:  # None: a handler set outside Python, which could not be put back
            signal.signal(s, lambda signum, frame: held.append(signum))
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if _MASKS else None
    try:
        yield
    finally:
        if mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a SIGINT pending meanwhile is held now
        for s, handler in previous.items():
            if handler is not None:
                signal.signal(s, handler)
        for signum in dict.fromkeys(held):
            signal.raise_signal(signum)


def ignore_ctrl_c() -> None:
    """In a worker: ignore SIGINT from now on, and discard one that came while it was blocked."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if _MASKS:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def worker_init() -> None:
    """Initialiser of a pool's worker, one per core: torch, if the work imports it, must not start a
    thread pool in each; and Ctrl-C is the main process's to handle."""
    os.environ["OMP_NUM_THREADS"] = "1"
    ignore_ctrl_c()
