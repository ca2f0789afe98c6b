"""numba's cache for the simulation core, kept consistent across modules; how state bundles enter the kernels.

numba checks a cached kernel only against the file that defines it (its content since numba 0.62,
its modification time before), yet the step kernels of :mod:`sparus_gym.envs.simulation` compile in
functions of :mod:`~sparus_gym.sim.vehicle`, :mod:`~sparus_gym.sim.world`, :mod:`~sparus_gym.sim.current`…: an
edit to one of those, or an upgrade that changes one of them, would leave a stale kernel in the cache
that still runs the old physics. :func:`drop_stale_kernels`, run as numba is imported in a process
that imported the package (or with the package, if numba came first), before any kernel is loaded,
deletes every cached kernel of these modules when any of them differs from what the cache was built from.

The components hand their kernels their state as bundles, NamedTuples of arrays (``SparusII.state``…).
A bundle passes from Python into a kernel as a plain tuple (:func:`plain`), which the kernel names again
on entry (``s = VehicleState(*s)``): numba types a NamedTuple argument by its class and field names on
every call, some 1.5 µs each, a plain tuple by its items alone, as cheaply as that many arguments.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

__all__ = ["KERNEL_MODULES", "drop_stale_kernels", "plain"]

#: The modules whose numba kernels call one another.
KERNEL_MODULES = ("sim/vehicle", "sim/current", "sim/navigation", "sim/world", "sim/raycast", "sim/sonar",
                  "sim/detector", "sim/memory", "planning/route", "planning/arcs", "planning/progress",
                  "planning/move_base", "maps/generators", "envs/observation", "envs/simulation", "envs/sparus_msis")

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
            for stem in {Path(name).name for name in modules}:
                for kernel in [*cache.glob(f"{stem}.*.nbi"), *cache.glob(f"{stem}.*.nbc")]:
                    kernel.unlink(missing_ok=True)
            stamp.write_text(digest)
        except OSError:  # a read-only cache is never written by this install either
            pass


def plain(bundle: tuple) -> tuple:
    """``bundle`` (a NamedTuple) as the plain tuple of its fields, the form a kernel takes it in from Python."""
    return tuple(bundle)
