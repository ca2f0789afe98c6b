"""The distance left to the goal that the ``progress`` reward pays for, per metre gained.

``reward.progress_metric="straight"`` (the default) measures it to the goal's centre as the crow flies.
``"geodesic"`` measures it along the shortest 8-connected path the hull can take through the true map,
on cells of 0.25 m (the SPL reference's grid) whose centres lie more than the hull's radius from a
collidable obstacle: a detour along a breakwater to its opening, or out of a bay, then pays as
progress, and pressing against a wall the goal lies beyond does not. It is training-time shaping, as
the geodesic distance of embodied navigation benchmarks is: the reward may know the map, the policy
never sees it. Being a potential's differences, it sums over an episode to the distance made good
along the path.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sparus_gym.maps import Map
from sparus_gym.maps.grid import blocked_cells
from sparus_gym.planning.route import distance_field

__all__ = ["GEODESIC_RESOLUTION", "GoalDistance", "geodesic_field"]

#: Cell size of the geodesic field [m].
GEODESIC_RESOLUTION = 0.25


def geodesic_field(m: Map, hull_radius: float, resolution: float = GEODESIC_RESOLUTION) -> np.ndarray:
    """Length [m] of the shortest 8-connected path from each cell centre to the goal's cell (inf where none).

    Cells whose centres are within ``hull_radius`` of a collidable obstacle's cells are closed; the
    goal's cell is open whatever lies beside it. Rows are y, columns x, as the map's grids.
    """
    free = ~blocked_cells(m, hull_radius, resolution, hull_radius)
    ny, nx = free.shape
    gi = min(max(math.floor(m.goal.y / resolution), 0), ny - 1)
    gj = min(max(math.floor(m.goal.x / resolution), 0), nx - 1)
    return distance_field(free, np.array([gi]), np.array([gj]), resolution)


class GoalDistance:
    """The progress metric's distance to the goal, for a batch of envs.

    Args:
        metric: ``"straight"`` or ``"geodesic"`` (``reward.progress_metric``).
        hull_radius: The vehicle's [m], for the geodesic field's closed cells.
        n: Number of envs.
    """

    def __init__(self, metric: str, hull_radius: float, n: int) -> None:
        self.geodesic = metric == "geodesic"
        self.hull_radius = hull_radius
        self.fields = np.full((n, 0, 0), np.inf)  # per env, grown to the largest map met
        self.shape = np.zeros((n, 2), dtype=np.int64)
        self._out = np.zeros(n)

    def reset(self, row: int, world_map: Map) -> None:
        """Env ``row`` starts an episode on ``world_map``: its field, when geodesic."""
        if not self.geodesic:
            return
        field = geodesic_field(world_map, self.hull_radius)
        ny, nx = field.shape
        if ny > self.fields.shape[1] or nx > self.fields.shape[2]:
            grown = np.full((len(self.fields), max(ny, self.fields.shape[1]), max(nx, self.fields.shape[2])), np.inf)
            grown[:, : self.fields.shape[1], : self.fields.shape[2]] = self.fields
            self.fields = grown
        self.fields[row] = np.inf
        self.fields[row, :ny, :nx] = field
        self.shape[row] = ny, nx

    def measure(self, x: np.ndarray, y: np.ndarray, previous: np.ndarray) -> np.ndarray:
        """The geodesic distance of every env at true ``x``, ``y`` [m] (its ``previous`` one where the hull
        stands on closed cells only); the array is reused by the next call. Only for the geodesic metric."""
        _lookup(self.fields, self.shape, GEODESIC_RESOLUTION, x, y, previous, self._out)
        return self._out


@njit(cache=True)
def _lookup(fields, shape, res, x, y, previous, out):  # pragma: no cover - compiled
    """Bilinear interpolation between the four cell centres around each point, over those of them
    that are open; a point among closed cells only keeps its previous distance (no progress)."""
    for e in range(out.shape[0]):
        ny, nx = shape[e, 0], shape[e, 1]
        if ny == 0:  # an env not reset yet
            out[e] = previous[e]
            continue
        fx, fy = x[e] / res - 0.5, y[e] / res - 0.5
        j0, i0 = math.floor(fx), math.floor(fy)
        tx, ty = fx - j0, fy - i0
        total, weight = 0.0, 0.0
        for di in (0, 1):
            for dj in (0, 1):
                i = min(max(i0 + di, 0), ny - 1)
                j = min(max(j0 + dj, 0), nx - 1)
                value = fields[e, i, j]
                if math.isfinite(value):
                    w = (ty if di else 1.0 - ty) * (tx if dj else 1.0 - tx)
                    total += w * value
                    weight += w
        out[e] = total / weight if weight > 0.0 else previous[e]
