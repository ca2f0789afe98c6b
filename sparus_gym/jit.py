"""numba's cache for the simulation core, kept consistent across modules.

numba checks a cached kernel only against the file that defines it (its content since numba 0.62,
its modification time before), yet the step kernels of :mod:`sparus_gym.simulation` compile in
functions of :mod:`~sparus_gym.vehicle`, :mod:`~sparus_gym.world`, :mod:`~sparus_gym.current`…: an
edit to one of those, or an upgrade that changes one of them, would leave a stale kernel in the cache
that still runs the old physics. :func:`drop_stale_kernels`, run as numba is imported in a process
that imported the package (or with the package, if numba came first), before any kernel is loaded,
deletes every cached kernel of these modules when any of them differs from what the cache was built from.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

__all__ = ["KERNEL_MODULES", "drop_stale_kernels", "warm_up"]

#: The modules whose numba kernels call one another.
KERNEL_MODULES = ("vehicle", "current", "navigation", "world", "raycast", "sonar", "detector", "memory",
                  "observation", "route", "arcs", "progress", "simulation")

_STAMP = "sparus_gym-kernels.sha256"  # beside the cached kernels: the digest of the sources they came from


def _cache_dir(source: Path) -> Path | None:
    """Where numba caches the kernels of ``source``: the first of its own locators that accepts it."""
    try:
        from numba.core import caching

        # CacheImpl since numba 0.62, _CacheImpl before.
        impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl  # type: ignore[attr-defined]
        for locator_class in impl._locator_classes:
            locator = locator_class.from_function(_cache_dir, str(source))
            if locator is not None:
                return Path(locator.get_cache_path())
    except (ImportError, AttributeError, OSError):  # another numba layout: its default, in the tree
        return source.parent / "__pycache__"
    return None


def drop_stale_kernels(folder: Path | None = None, modules: tuple[str, ...] = KERNEL_MODULES) -> None:
    """Delete the cached kernels of ``modules`` (in ``folder``, the package's by default) unless the
    cache was built from the modules as they are now, then record what it is built from."""
    here = folder or Path(__file__).parent
    paths = [here / f"{name}.py" for name in modules]
    try:
        digest = hashlib.sha256(b"".join(p.read_bytes() for p in paths)).hexdigest()
    except OSError:  # e.g. a zipped install: numba cannot cache there anyway
        return
    for cache in {_cache_dir(p) for p in paths} - {None}:
        assert cache is not None
        stamp = cache / _STAMP
        try:
            if stamp.read_text() == digest:
                continue
        except OSError:  # no stamp yet: a cache from before this check, or none
            pass
        try:
            for name in modules:
                for kernel in [*cache.glob(f"{name}.*.nbi"), *cache.glob(f"{name}.*.nbc")]:
                    kernel.unlink(missing_ok=True)
            stamp.write_text(digest)
        except OSError:  # a read-only cache is never written by this install either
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
