"""Global planner on a costmap: Dijkstra over the 8-connected grid with navfn's cost translation."""

from __future__ import annotations

import numpy as np

from sparus_gym.maps.paths import cheapest_path, grid_graph
from sparus_gym.route import navfn_weight

__all__ = ["grid_path"]


def grid_path(cost: np.ndarray, start: tuple[int, int], goal: tuple[int, int], passable: np.ndarray) -> np.ndarray:
    """Cheapest 8-connected path of cells from ``start`` to ``goal`` (rows, cols), or an empty array.

    A step costs its length (1 or √2 cells) times navfn's ``(50 + 0.8 c) / 50`` for the mean
    inflation cost ``c`` of its two cells, so the path keeps away from obstacles where it can.
    """
    if not (passable[start] and passable[goal]):
        return np.zeros((0, 2), dtype=int)
    graph = grid_graph(passable, weight=navfn_weight(cost))
    cols = cost.shape[1]
    _, cells = cheapest_path(graph, start[0] * cols + start[1], np.array([goal[0] * cols + goal[1]]))
    return np.stack(np.divmod(cells, cols), axis=1)
