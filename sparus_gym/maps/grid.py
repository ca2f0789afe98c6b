"""Rasterisation: occupancy and clearance grids of a map, and the cells too close to its obstacles."""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence

import numpy as np
from scipy import ndimage

from sparus_gym.maps.model import HULL_RADIUS, Circle, Map, Point

__all__ = ["blocked_cells", "clearance_grid", "rasterize"]


def _grid_shape(m: Map, resolution: float) -> tuple[int, int]:
    if not (math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution must be a positive number, got {resolution!r}")
    # The tolerance keeps an exact multiple (120 m / 0.25 m) from gaining a sliver column.
    return math.ceil(m.size[1] / resolution - 1e-9), math.ceil(m.size[0] / resolution - 1e-9)


def _window_cells(
    shape: tuple[int, int], resolution: float, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The cells whose centres lie in boxes ``lo`` = (xmin, ymin) .. ``hi`` = (xmax, ymax), one box per row.

    Returns, for all boxes' cells in one list: the box's index, the cell's row and column, and the
    x and y of its centre.
    """
    first = np.ceil(lo / resolution - 0.5)
    last = np.floor(hi / resolution - 0.5) + 1
    # Clipping both ends to the grid keeps every non-empty window as it is and every empty one empty.
    ny, nx = shape
    i0, i1 = np.clip(first[:, 1], 0, ny).astype(np.intp), np.clip(last[:, 1], 0, ny).astype(np.intp)
    j0, j1 = np.clip(first[:, 0], 0, nx).astype(np.intp), np.clip(last[:, 0], 0, nx).astype(np.intp)
    cols = np.maximum(j1 - j0, 0)
    count = np.maximum(i1 - i0, 0) * cols
    k = np.repeat(np.arange(count.size), count)
    r, c = np.divmod(np.arange(k.size) - np.repeat(np.cumsum(count) - count, count), cols[k])
    i, j = i0[k] + r, j0[k] + c
    return k, i, j, (j + 0.5) * resolution, (i + 0.5) * resolution


# The fills test the cells of all shapes at once; per cell they compute exactly what filling one
# shape at a time over its own window did.


def _fill_circles(grid: np.ndarray, resolution: float, circles: Sequence[Circle]) -> None:
    c = np.array([(o.x, o.y, o.radius) for o in circles], dtype=float)
    r2 = np.array([o.radius**2 for o in circles], dtype=float)  # Python's power, as one circle at a time
    k, i, j, x, y = _window_cells(grid.shape, resolution, c[:, :2] - c[:, 2:], c[:, :2] + c[:, 2:])
    inside = (x - c[k, 0]) ** 2 + (y - c[k, 1]) ** 2 <= r2[k]
    grid[i[inside], j[inside]] = True


def _fill_convex(grid: np.ndarray, resolution: float, parts: Sequence[Sequence[Point]]) -> None:
    """Fill counter-clockwise convex polygons."""
    sizes = np.array([len(part) for part in parts])
    vertices = np.array(list(itertools.chain.from_iterable(itertools.chain.from_iterable(parts))), dtype=float)
    # Every part padded to n vertices by repeating its last one: the added edges have length 0, and
    # their test (0 >= 0) passes everywhere.
    n = int(sizes.max())
    first = np.cumsum(sizes) - sizes
    p = vertices.reshape(-1, 2)[first[:, None] + np.minimum(np.arange(n), sizes[:, None] - 1)]  # (parts, n, 2)
    k, i, j, x, y = _window_cells(grid.shape, resolution, p.min(axis=1), p.max(axis=1))
    e = (np.roll(p, -1, axis=1) - p)[k]
    q = p[k]
    # The inside lies left of every edge: ex (y - py) - ey (x - px) >= 0.
    inside = np.all(e[:, :, 0] * (y[:, None] - q[:, :, 1]) - e[:, :, 1] * (x[:, None] - q[:, :, 0]) >= 0, axis=1)
    grid[i[inside], j[inside]] = True


def rasterize(m: Map, resolution: float, hull_radius: float = HULL_RADIUS, collidable_only: bool = True) -> np.ndarray:
    """Occupancy grid of the map.

    Args:
        m: The map.
        resolution: Cell size [m]; cell ``(i, j)`` has its centre at ``((j + 0.5) r, (i + 0.5) r)``.
        hull_radius: Decides which obstacles are collidable.
        collidable_only: Leave out obstacles the vehicle passes over.

    Returns:
        Bool array ``(ny, nx)``, True where an obstacle covers the cell centre.
    """
    grid = np.zeros(_grid_shape(m, resolution), dtype=bool)
    obstacles = [o for o in m.obstacles if not collidable_only or m.collidable(o, hull_radius)]
    circles = [o for o in obstacles if isinstance(o, Circle)]
    parts = [part for o in obstacles if not isinstance(o, Circle) for part in o.parts]
    if circles:
        _fill_circles(grid, resolution, circles)
    if parts:
        _fill_convex(grid, resolution, parts)
    return grid


def clearance_grid(m: Map, resolution: float, hull_radius: float = HULL_RADIUS) -> np.ndarray:
    """Distance from each cell centre to the nearest collidable obstacle cell [m], 0 on obstacles.

    Map borders are not obstacles here (inf everywhere on an empty map); the grid itself covers only
    the map, so paths over it stay inside. Distances are between cell centres, so they overestimate
    the true clearance by up to one cell.
    """
    return _distances(rasterize(m, resolution, hull_radius), resolution)


def _distances(occupied: np.ndarray, resolution: float) -> np.ndarray:
    if not occupied.any():
        return np.full(occupied.shape, np.inf)
    return ndimage.distance_transform_edt(~occupied) * resolution


_MAX_DISC = 64  # [cells]; wider clearances fall back to the distance transform


@functools.lru_cache(maxsize=32)
def _disc(clearance: float, resolution: float) -> tuple[tuple[int, int], ...] | None:
    """Offsets ``(di, dj)`` between cells whose :func:`clearance_grid` distance is <= ``clearance``.

    That distance is ``sqrt(di² + dj²) * resolution``, computed here with the same floating-point
    operations as the distance transform; the offsets come as rows, ``(di, w)`` for ``|dj| <= w``.
    None when the disc is more than ``_MAX_DISC`` cells wide (or ``clearance`` is not a number).
    """
    if clearance < 0:
        return ()
    if not clearance / resolution <= _MAX_DISC:
        return None
    reach = int(clearance / resolution) + 1
    rows = []
    for di in range(-reach, reach + 1):
        w = -1
        while w < reach and math.sqrt(di * di + (w + 1) ** 2) * resolution <= clearance:
            w += 1
        if w >= 0:
            rows.append((di, w))
    return tuple(rows)


def _dilate(occupied: np.ndarray, disc: tuple[tuple[int, int], ...]) -> np.ndarray:
    """Cells within ``disc`` (rows ``(di, w)`` of offsets, as from :func:`_disc`) of an occupied cell."""
    ny, nx = occupied.shape
    out = np.zeros_like(occupied)
    if not occupied.any():
        return out
    widened: dict[int, np.ndarray] = {}  # occupied grown sideways by w cells, per half width w
    grown, done = occupied.copy(), 0
    for w in sorted({w for _, w in disc}):
        for d in range(done + 1, min(w, nx) + 1):
            grown[:, d:] |= occupied[:, :-d]
            grown[:, :-d] |= occupied[:, d:]
        widened[w], done = grown.copy(), w
    for di, w in disc:
        if abs(di) < ny:
            out[max(0, -di) : ny - max(0, di)] |= widened[w][max(0, di) : ny - max(0, -di)]
    return out


def blocked_cells(m: Map, clearance: float, resolution: float, hull_radius: float = HULL_RADIUS) -> np.ndarray:
    """Cells that are not free with ``clearance``: exactly ``clearance_grid(m, resolution, hull_radius) <= clearance``.

    Dilating the raster by the disc of cell offsets within ``clearance`` gives the same cells as the
    distance transform, for a fraction of its cost.
    """
    occupied = rasterize(m, resolution, hull_radius)
    disc = _disc(clearance, resolution)
    if disc is None:
        return _distances(occupied, resolution) <= clearance
    return _dilate(occupied, disc)
