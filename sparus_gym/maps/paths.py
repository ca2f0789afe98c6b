"""Paths over the grid: connectivity, feasibility, the grid graph, Dijkstra and the shortest route of a map."""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from sparus_gym.maps.grid import blocked_cells
from sparus_gym.maps.model import HULL_RADIUS, Map

__all__ = [
    "cheapest_path",
    "connected",
    "grid_graph",
    "is_feasible",
    "line_blocked",
    "shortest_path",
    "shortest_path_length",
]

_NO_CELLS = np.zeros(0, dtype=np.intp)
_NO_CELLS.flags.writeable = False


def _route_cells(m: Map, shape: tuple[int, int], resolution: float) -> tuple[int, np.ndarray]:
    """Flat index of the start's cell; flat indices (ascending) of the cells with centres in the goal circle."""
    ny, nx = shape
    si = min(max(int(m.start.y / resolution), 0), ny - 1)
    sj = min(max(int(m.start.x / resolution), 0), nx - 1)
    g, r = m.goal, m.goal.radius
    # Only cells up to one cell beyond the circle's bounding box can have their centres in it.
    i0, i1 = max(0, math.floor((g.y - r) / resolution) - 1), min(ny, math.ceil((g.y + r) / resolution) + 1)
    j0, j1 = max(0, math.floor((g.x - r) / resolution) - 1), min(nx, math.ceil((g.x + r) / resolution) + 1)
    xs = (np.arange(j0, j1) + 0.5) * resolution
    ys = (np.arange(i0, i1) + 0.5) * resolution
    rows, cols = np.nonzero((xs[None, :] - g.x) ** 2 + (ys[:, None] - g.y) ** 2 <= g.radius**2)
    # A goal smaller than a cell may contain no centre; its own cell stands in (indices wrap as numpy's do).
    gi, gj = min(int(g.y / resolution), ny - 1) % ny, min(int(g.x / resolution), nx - 1) % nx
    return si * nx + sj, np.union1d((rows + i0) * nx + cols + j0, gi * nx + gj)


def connected(m: Map, free: np.ndarray, resolution: float) -> bool:
    """Whether the start's cell is free and joined 8-ways through ``free`` cells to a free cell of the goal circle."""
    start, goal = _route_cells(m, free.shape, resolution)
    goal = goal[free.flat[goal]]
    if not free.flat[start] or not goal.size:
        return False
    blocked_rows = np.flatnonzero(~free.all(axis=1))
    if not blocked_rows.size:
        return True
    blocked_cols = np.flatnonzero(~free.all(axis=0))
    # Only the box around the blocked cells, one cell wider on every side, is labelled. Every cell
    # outside it is free, and so is the box's outer ring on every side where the grid goes on: a path
    # through the outside can follow that ring instead, so cells of the box are connected in the grid
    # exactly when they are in the box, and an outside cell joins the nearest cell of the ring.
    ny, nx = free.shape
    i0, i1 = max(blocked_rows[0] - 1, 0), min(blocked_rows[-1] + 2, ny)
    j0, j1 = max(blocked_cols[0] - 1, 0), min(blocked_cols[-1] + 2, nx)
    labels, _ = ndimage.label(free[i0:i1, j0:j1], structure=np.ones((3, 3), dtype=int))

    def label(cells: np.ndarray) -> np.ndarray:
        i, j = np.divmod(cells, nx)
        return labels[np.clip(i, i0, i1 - 1) - i0, np.clip(j, j0, j1 - 1) - j0]

    return bool(np.any(label(goal) == label(np.array([start]))))


def is_feasible(m: Map, clearance: float = 0.6, resolution: float = 0.25, hull_radius: float = HULL_RADIUS) -> bool:
    """Whether a disc of radius ``clearance`` [m] can travel from the start to the goal circle.

    Free cells are those whose :func:`~sparus_gym.maps.clearance_grid` value (for a vehicle of
    ``hull_radius``) exceeds ``clearance``; they connect 8-ways, and the start's cell must be free and
    connected to a free cell inside the goal circle.
    """
    return connected(m, ~blocked_cells(m, clearance, resolution, hull_radius), resolution)


def grid_graph(passable: np.ndarray, resolution: float = 1.0, weight: np.ndarray | None = None) -> csr_matrix:
    """8-connected graph over passable cells, edges weighted by the distance between centres.

    With ``weight`` (one value per cell) an edge costs its length times the mean weight of its two
    cells. Each edge appears once, from a cell to its right, down-left, down or down-right neighbour
    (so search it with ``directed=False``). Built straight as CSR, cell by cell and in that order of
    the neighbours' indices: the matrix ``coo_matrix.tocsr`` makes from the same edges.
    """
    ny, nx = passable.shape
    straight, diagonal = resolution * math.hypot(0, 1), resolution * math.hypot(1, 1)
    steps = ((0, 1, straight), (1, -1, diagonal), (1, 0, straight), (1, 1, diagonal))
    has = np.zeros((ny, nx, 4), dtype=bool)  # whether a cell has an edge in each of the 4 steps
    for k, (di, dj, _) in enumerate(steps):
        src = (slice(0, ny - di), slice(max(0, -dj), nx - max(0, dj)))
        dst = (slice(di, ny), slice(max(0, dj), nx + min(0, dj)))
        has[(*src, k)] = passable[src] & passable[dst]
    edges = np.flatnonzero(has)  # 4 * cell + step, by cell and then by step: the CSR order
    cells, which = edges >> 2, edges & 3
    offsets = np.array([di * nx + dj for di, dj, _ in steps])
    costs = np.array([length for _, _, length in steps])[which]
    neighbours = cells + offsets[which]
    if weight is not None:
        w = weight.ravel()
        costs = costs * 0.5 * (w[cells] + w[neighbours])
    counts = np.zeros(ny * nx, dtype=np.intp)  # edges per cell
    for step_has in has.reshape(ny * nx, 4).T:
        counts += step_has
    indptr = np.concatenate([[0], np.cumsum(counts)])
    return csr_matrix((costs, neighbours, indptr), shape=(ny * nx,) * 2)


def cheapest_path(graph: csr_matrix, start: int, targets: np.ndarray) -> tuple[float, np.ndarray]:
    """Dijkstra from node ``start`` to the nearest of ``targets``: its cost, and its nodes from ``start`` on.

    The nodes are a read-only array; the cost is inf and the array empty when no target can be reached.
    """
    dist, pred = dijkstra(graph, directed=False, indices=start, return_predecessors=True)
    best = int(targets[np.argmin(dist[targets])])
    if not math.isfinite(dist[best]):
        return math.inf, _NO_CELLS
    nodes = [best]
    while nodes[-1] != start:
        nodes.append(int(pred[nodes[-1]]))
    path = np.array(nodes[::-1], dtype=np.intp)
    path.flags.writeable = False
    return float(dist[best]), path


def _grid_route(m: Map, clearance: float, resolution: float, hull_radius: float) -> tuple[float, np.ndarray, int]:
    """Length of the shortest free-cell path, its cells (flat indices, read-only) and the grid width."""
    free = ~blocked_cells(m, clearance, resolution, hull_radius)
    start, goal = _route_cells(m, free.shape, resolution)
    targets = goal[free.flat[goal]]
    if not free.flat[start] or not targets.size:
        return math.inf, _NO_CELLS, free.shape[1]
    length, cells = cheapest_path(grid_graph(free, resolution), start, targets)
    return length, cells, free.shape[1]


@functools.lru_cache(maxsize=256)
def _cached_route(m: Map, clearance: float, resolution: float, hull_radius: float) -> tuple[float, np.ndarray, int]:
    return _grid_route(m, clearance, resolution, hull_radius)


def _route(m: Map, clearance: float, resolution: float, hull_radius: float) -> tuple[float, np.ndarray, int]:
    """:func:`_grid_route`, computed once per map: maps are frozen, so equal maps share the result."""
    try:
        hash(m)
    except TypeError:  # a hand-built map holding a list: nothing to key a cache on
        return _grid_route(m, clearance, resolution, hull_radius)
    return _cached_route(m, clearance, resolution, hull_radius)


def shortest_path_length(
    m: Map, clearance: float = 0.6, resolution: float = 0.25, hull_radius: float = HULL_RADIUS
) -> float:
    """Length [m] of the shortest 8-connected grid path from the start's cell into the goal circle.

    Free cells are as in :func:`is_feasible`. The path moves between cell centres in the grid's 8
    directions, so it is an upper bound of the Euclidean shortest path with the same clearance, up to
    the cell size (legs off those directions cost up to 8 % more): good enough as the reference of SPL.
    Results are cached per (map, clearance, resolution, hull radius), 256 of them.

    Returns:
        The length, or inf when the goal cannot be reached.
    """
    return _route(m, clearance, resolution, hull_radius)[0]


def shortest_path(
    m: Map, clearance: float = 0.6, resolution: float = 0.25, hull_radius: float = HULL_RADIUS
) -> np.ndarray:
    """Waypoints ``(n, 2)`` [m] of the path measured by :func:`shortest_path_length`.

    They are the centres of the path's cells, from the start's cell to the first cell in the goal
    circle; empty ``(0, 2)`` when the goal cannot be reached.
    """
    _, cells, nx = _route(m, clearance, resolution, hull_radius)
    i, j = np.divmod(cells, nx)
    return np.column_stack([(j + 0.5) * resolution, (i + 0.5) * resolution]).reshape(-1, 2)


def line_blocked(m: Map, blocked: np.ndarray, resolution: float, path: np.ndarray | None = None) -> bool:
    """Whether the straight start→goal segment, or the polyline through ``path`` (k, 2) [m] if given,
    passes a blocked cell (within the clearance of an obstacle)."""
    points = np.array([[m.start.x, m.start.y], [m.goal.x, m.goal.y]]) if path is None else path
    for (x0, y0), (x1, y1) in zip(points[:-1].tolist(), points[1:].tolist(), strict=True):
        t = np.linspace(0.0, 1.0, max(2, math.ceil(2 * math.hypot(x1 - x0, y1 - y0) / resolution)))
        i = np.clip(((y0 + t * (y1 - y0)) / resolution).astype(int), 0, blocked.shape[0] - 1)
        j = np.clip(((x0 + t * (x1 - x0)) / resolution).astype(int), 0, blocked.shape[1] - 1)
        if np.any(blocked[i, j]):
            return True
    return False
