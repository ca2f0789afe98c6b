"""numba's cache for the simulation core, kept consistent across modules.

numba checks a cached kernel only against the file that defines it, yet the step kernels of
:mod:`sparus_gym.simulation` compile in functions of :mod:`~sparus_gym.vehicle`,
:mod:`~sparus_gym.world`, :mod:`~sparus_gym.navigation`…: an edit to one of those would leave a
stale kernel in the cache. :func:`align_stamps`, run when the package is imported and before any
kernel module is, gives every kernel module the modification time of the newest one, so an edit
anywhere invalidates every cached kernel.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

__all__ = ["KERNEL_MODULES", "align_stamps", "warm_up"]

#: The modules whose numba kernels call one another.
KERNEL_MODULES = ("vehicle", "navigation", "world", "geometry", "sonar", "detector", "memory", "observation",
                  "simulation")


def align_stamps(folder: Path | None = None) -> None:
    """Set the modification time of every kernel module (in ``folder``, the package's by default) to the
    newest one's, where the files are writable."""
    here = folder or Path(__file__).parent
    paths = [here / f"{name}.py" for name in KERNEL_MODULES]
    try:
        stamps = [p.stat() for p in paths]
    except OSError:  # e.g. a zipped install: numba cannot cache there anyway
        return
    newest = max(s.st_mtime_ns for s in stamps)
    for path, stamp in zip(paths, stamps, strict=True):
        if stamp.st_mtime_ns != newest:
            try:
                os.utime(path, ns=(stamp.st_atime_ns, newest))
            except OSError:  # a read-only install is never edited in place
                pass


def warm_up(**env_kwargs: Any) -> None:
    """Compile, or load from the cache, every kernel an env made with ``env_kwargs`` runs.

    Call it in a parent process before starting workers: they then only read the cache instead of
    all compiling the same kernels at once (about 20 s each on a cold cache, see the README).
    """
    from .envs.sparus_msis import SparusMSISEnv

    env = SparusMSISEnv(**env_kwargs)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()
