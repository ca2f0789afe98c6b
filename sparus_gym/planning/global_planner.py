"""Global planner on a costmap: Dijkstra over the 8-connected grid with navfn's cost translation."""

from __future__ import annotations

import numpy as np

from sparus_gym.planning.route import cheapest_cells, navfn_weight

__all__ = ["grid_path"]


def grid_path(cost: np.ndarray, start: tuple[int, int], goal: tuple[int, int], passable: np.ndarray) -> np.ndarray:
    """Cheapest 8-connected path of cells from ``start`` to ``goal`` (rows, cols), or an empty array.

    A step costs its length (1 or √2 cells) times navfn's ``(50 + 0.8 c) / 50`` for the mean
    inflation cost ``c`` of its two cells, so the path keeps away from obstacles where it can.
    """
    if not (passable[start] and passable[goal]):
        return np.zeros((0, 2), dtype=int)
    return cheapest_cells(np.where(passable, navfn_weight(cost), np.inf), start, goal)
