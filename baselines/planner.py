"""Global planner on a costmap: Dijkstra over the 8-connected grid with navfn's cost translation."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

__all__ = ["grid_path"]

_NEIGHBOURS = ((0, 1), (1, 0), (1, 1), (1, -1))  # each undirected edge once


def grid_path(cost: np.ndarray, start: tuple[int, int], goal: tuple[int, int], passable: np.ndarray) -> np.ndarray:
    """Cheapest 8-connected path of cells from ``start`` to ``goal`` (rows, cols), or an empty array.

    A step costs its length (1 or √2 cells) times navfn's ``(50 + 0.8 c) / 50`` for the mean
    inflation cost ``c`` of its two cells, so the path keeps away from obstacles where it can.
    """
    rows, cols = cost.shape
    if not (passable[start] and passable[goal]):
        return np.zeros((0, 2), dtype=int)
    index = np.arange(rows * cols).reshape(rows, cols)
    weight = 1.0 + 0.016 * cost  # (50 + 0.8 c) / 50
    src, dst, w = [], [], []
    for dr, dc in _NEIGHBOURS:
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = (slice(r0, r1), slice(c0, c1))
        b = (slice(r0 + dr, r1 + dr), slice(c0 + dc, c1 + dc))
        ok = passable[a] & passable[b]
        length = float(np.hypot(dr, dc))
        src.append(index[a][ok])
        dst.append(index[b][ok])
        w.append(length * 0.5 * (weight[a][ok] + weight[b][ok]))
    graph = coo_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))), shape=(rows * cols,) * 2)
    s, g = index[start], index[goal]
    dist, pred = dijkstra(graph.tocsr(), directed=False, indices=s, return_predecessors=True)
    if not np.isfinite(dist[g]):
        return np.zeros((0, 2), dtype=int)
    path = [g]
    while path[-1] != s:
        path.append(pred[path[-1]])
    cells = np.array(path[::-1])
    return np.stack([cells // cols, cells % cols], axis=1)
