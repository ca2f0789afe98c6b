"""The way to the goal through what the sonar has seen: a global plan on each env's occupancy grid, which
the ``sectors-route`` observation reads as the bearing of a point some metres along it.

The plan is navfn's, on the grid of :class:`~sparus_gym.sim.memory.OccupancyGrid`: Dijkstra over the
8-connected cells, from the goal, so one search gives the cost to the goal from every cell and the
route from wherever the vehicle has got to follows the steepest descent of that field. A step costs its
length times ``1 + 0.016 c`` (navfn's ``(50 + 0.8 c) / 50``) for the mean inflation cost ``c`` of its two
cells, ``252 exp(-k (d - r_inscribed))`` out to the inflation radius (costmap_2d's ``computeCost``), so
the route keeps off obstacles where it can. Cells within the inscribed radius of an occupied cell, or
within the edge margin of the operating area's edge, are impassable; so are unknown cells within
``unknown_distance`` of an occupied one: a hole between the columns the sonar has picked out of a
breakwater is a gap it has not seen through, not an opening (the DWA's rule, :mod:`sparus_gym.planning.move_base`).

A search over the whole grid (Dial's buckets, exact) costs far more than the rest of a step, so an env
replans only when its grid has changed since its last plan, and at most
every ``period`` seconds; the field of the last plan stays valid wherever the vehicle has moved since.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, vectorize

from sparus_gym.config import ObservationConfig
from sparus_gym.sim.memory import OCCUPIED, UNKNOWN, OccupancyGrid

__all__ = ["ROUTE_FIELDS", "RoutePlanner", "cheapest_cells", "distance_field", "inflation_cost", "navfn_weight",
           "plan_passable"]

#: What :meth:`RoutePlanner.guide` gives per env, all in [-1, 1].
ROUTE_FIELDS = (
    "route_sin",  # sine of the bearing, from the estimated heading, of the point `route_lookahead` along the route
    "route_cos",
    "route_detour",  # route cost to the goal / straight-line distance - 1, clipped to [0, 1]; 1 when no route
)


# The cell rules of move_base's global plan, shared with the DWA's costmap (baselines/): ufuncs, so
# that numpy arrays and compiled kernels get the same numbers.


@vectorize(["float64(float64, float64, float64, float64)"], cache=True)
def inflation_cost(distance, inscribed, radius, scaling):  # pragma: no cover - compiled
    """costmap_2d's ``computeCost`` of a cell ``distance`` [m] from the nearest obstacle: 254 on it, 253
    within the ``inscribed`` radius, ``floor(252 exp(-scaling (d - inscribed)))`` out to ``radius``, 0 beyond."""
    if distance == 0.0:
        return 254.0
    if distance <= inscribed:
        return 253.0
    if distance <= radius:
        return math.floor(252.0 * math.exp(-scaling * (distance - inscribed)))
    return 0.0


@vectorize(["float64(float64)"], cache=True)
def navfn_weight(cost):  # pragma: no cover - compiled
    """Cost per metre of crossing a cell of inflation ``cost``: navfn's ``(50 + 0.8 c) / 50``."""
    return 1.0 + 0.016 * cost


@vectorize(["boolean(float64, boolean, float64, float64)"], cache=True)
def plan_passable(distance, unknown, inscribed, unknown_distance):  # pragma: no cover - compiled
    """Whether the plan may cross a cell ``distance`` [m] from the nearest obstacle: not within the
    ``inscribed`` radius, nor, if the cell is ``unknown``, within ``unknown_distance`` (inf: no unknown
    cell at all). A hole between obstacles the sonar has seen is a gap it has not seen through."""
    return distance > inscribed and not (unknown and distance <= unknown_distance)


class RoutePlanner:
    """Cost-to-goal fields of ``n`` envs over their occupancy grids.

    Args:
        config: The ``route_*`` fields: inscribed and inflation radii, the cost scaling, the unknown
            rule's distance, the edge margin, the replanning period and the lookahead.
        resolution: The occupancy grid's cell size [m].
        n: Number of envs.
    """

    def __init__(self, config: ObservationConfig, resolution: float, n: int = 1) -> None:
        self.resolution = resolution
        self.period = config.route_period
        self.lookahead = config.route_lookahead
        self.params = np.array([config.route_inscribed_radius, config.route_inflation_radius,
                                config.route_cost_scaling, config.route_unknown_distance, config.route_edge_margin])
        self.cost = np.full((n, 1, 1), np.inf)  # cost to the goal of each cell [m]
        self.plan_time = np.full(n, -np.inf)  # when each env last planned [s]
        self.plan_stamp = np.full(n, -1, dtype=np.int64)  # its grid's change count then

    def reset(self, row: int, grid: OccupancyGrid, goal: np.ndarray) -> None:
        """Plan env ``row``'s first route (its grid was just reset), to ``goal`` (x, y [m])."""
        self._plan(np.array([row]), grid, goal, 0.0)

    def update(self, grid: OccupancyGrid, goal: np.ndarray, time: np.ndarray, live: np.ndarray) -> None:
        """Replan the ``live`` envs whose grid changed since their last plan, ``period`` seconds ago or more."""
        due = live & (grid.changes != self.plan_stamp) & (time - self.plan_time >= self.period - 1e-9)
        if due.any():
            rows = np.flatnonzero(due)
            self._plan(rows, grid, goal, time[rows])

    def guide(self, pose: np.ndarray, goal: np.ndarray, grid_shape: np.ndarray, out: np.ndarray) -> np.ndarray:
        """The :data:`ROUTE_FIELDS` of every env at estimated ``pose`` (N, 3), written into ``out`` (N, 3)."""
        _guide(self.cost, grid_shape, self.resolution, pose, goal, self.lookahead, out)
        return out

    def _fit(self, grid: OccupancyGrid) -> None:
        """Grow the fields with the grid (an env reset on a larger area), keeping the other envs' plans."""
        if self.cost.shape[1:] != grid.cells.shape[1:]:
            grown = np.full((len(self.cost), *grid.cells.shape[1:]), np.inf)
            rows, cols = self.cost.shape[1:]
            grown[:, :rows, :cols] = self.cost
            self.cost = grown

    def _plan(self, rows: np.ndarray, grid: OccupancyGrid, goal: np.ndarray, time: float | np.ndarray) -> None:
        self._fit(grid)
        _plan(rows, grid.cells, grid.shape, grid.resolution, goal, self.params, self.cost)
        self.plan_time[rows] = time
        self.plan_stamp[rows] = grid.changes[rows]


def distance_field(passable: np.ndarray, rows: np.ndarray, cols: np.ndarray, resolution: float) -> np.ndarray:
    """Length [m] of the shortest 8-connected path from each cell centre to the nearest of the source
    cells ``(rows, cols)`` over the ``passable`` cells (inf where none can be reached); a source cell
    counts as passable. The lengths are those of scipy's Dijkstra on the same grid graph, bit for bit
    (:func:`_search`), and much faster on a DWA's local window.
    """
    weight = np.where(passable, 1.0, np.inf)
    weight[rows, cols] = 1.0
    field = np.empty(passable.shape)
    _search(weight, np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64), resolution, field)
    return field


def cheapest_cells(weight: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> np.ndarray:
    """Cells (n, 2: rows, cols) of the cheapest 8-connected path from ``start`` to ``goal`` over the cells
    of finite ``weight``, a step costing its length in cells times the mean weight of its two cells;
    empty when ``goal`` cannot be reached.

    The costs are those of scipy's Dijkstra on the same grid graph
    (:func:`~sparus_gym.maps.paths.grid_graph`) bit for bit (:func:`_search`), and so is the path
    wherever it is unique: of the neighbours a cell's cost came through, the cheapest to reach is its
    predecessor, as the first a heap settles is. Where two such neighbours cost exactly the same, the
    first of them in row-major order is taken, where a heap takes whichever its ties settle first: an
    equally cheap path.
    """
    field = np.empty(weight.shape)
    _search(weight, np.array([start[0]]), np.array([start[1]]), 1.0, field)
    if not math.isfinite(field[goal]):
        return np.zeros((0, 2), dtype=np.int64)
    return _backtrack(weight, field, goal[0], goal[1])


@njit(cache=True)
def _backtrack(weight, field, gi, gj):  # pragma: no cover - compiled
    """The cells from the search's source (cost 0) to (gi, gj), each step back to the cheapest neighbour
    whose cost plus the step's makes the cell's."""
    ny, nx = weight.shape
    diagonal = 1.4142135623730951
    path = [(gi, gj)]
    i, j = gi, gj
    while field[i, j] > 0.0:
        bi, bj, best = -1, -1, np.inf
        for di in range(-1, 2):
            for dj in range(-1, 2):
                ni, nj = i + di, j + dj
                if (di == 0 and dj == 0) or ni < 0 or ni >= ny or nj < 0 or nj >= nx:
                    continue
                if weight[ni, nj] == np.inf:
                    continue
                step = 0.5 * (diagonal if di != 0 and dj != 0 else 1.0) * (weight[ni, nj] + weight[i, j])
                if field[ni, nj] + step == field[i, j] and field[ni, nj] < best:
                    bi, bj, best = ni, nj, field[ni, nj]
        if bi < 0:
            raise ValueError("no predecessor: the field is not this weight's search")
        i, j = bi, bj
        path.append((i, j))
    out = np.empty((len(path), 2), dtype=np.int64)
    for k in range(len(path)):
        out[k, 0], out[k, 1] = path[len(path) - 1 - k]
    return out


@njit(cache=True)
def _plan(rows, cells, shape, res, goal, params, cost):  # pragma: no cover - compiled
    for e in rows:
        ny, nx = shape[e, 0], shape[e, 1]
        weight = _weights(cells[e, :ny, :nx], res, params)
        gi = min(max(math.floor(goal[e, 1] / res), 0), ny - 1)
        gj = min(max(math.floor(goal[e, 0] / res), 0), nx - 1)
        if not math.isfinite(weight[gi, gj]):
            weight[gi, gj] = 1.0  # the goal is where the mission ends, whatever lies beside it
        _search(weight, np.array([gi]), np.array([gj]), res, cost[e])


@njit(cache=True)
def _weights(cells, res, params):  # pragma: no cover - compiled
    """Cost per metre of crossing each cell; inf where impassable."""
    inscribed, inflation, scaling, unknown_distance, margin = params[0], params[1], params[2], params[3], params[4]
    reach = math.ceil(max(inflation, unknown_distance) / res)
    ny, nx = cells.shape
    # Distance from each cell's centre to the nearest occupied cell's, out to `reach` cells.
    dist = np.full((ny, nx), np.inf)
    for i in range(ny):
        for j in range(nx):
            if cells[i, j] != OCCUPIED:
                continue
            for a in range(max(0, i - reach), min(ny, i + reach + 1)):
                for b in range(max(0, j - reach), min(nx, j + reach + 1)):
                    dist[a, b] = min(dist[a, b], res * math.hypot(a - i, b - j))
    weight = np.empty((ny, nx))
    for i in range(ny):
        for j in range(nx):
            d = dist[i, j]
            edge = min((i + 0.5) * res, (ny - i - 0.5) * res, (j + 0.5) * res, (nx - j - 0.5) * res)
            if edge < margin or not plan_passable(d, cells[i, j] == UNKNOWN, inscribed, unknown_distance):
                weight[i, j] = np.inf
            else:
                weight[i, j] = navfn_weight(inflation_cost(d, inscribed, inflation, scaling))
    return weight


@njit(cache=True)
def _search(weight, si, sj, res, field):  # pragma: no cover - compiled
    """Dijkstra from the cells (si, sj) over the 8-connected cells of finite ``weight``: the cheapest cost
    to reach the nearest of them from every cell, written into ``field`` (inf where none can be reached).

    The queue is Dial's buckets, not a heap: every step costs at least ``res`` (weights are 1 or more),
    so with buckets narrower than that no cell of the lowest bucket can lower another's cost, and all of
    them are settled at once, in any order, with the costs a heap would give, bit for bit. The queued
    costs span one step's cost at most, so a ring of buckets holds them.
    """
    ny, nx = weight.shape
    # A border of impassable cells around the grid spares the bounds checks.
    w = nx + 2
    cost = np.full((ny + 2) * w, np.inf)
    pad = np.full((ny + 2) * w, np.inf)
    top = 1.0
    for i in range(ny):
        for j in range(nx):
            pad[(i + 1) * w + j + 1] = weight[i, j]
            if weight[i, j] < np.inf:
                top = max(top, weight[i, j])
    diagonal = 1.4142135623730951 * res
    offsets = np.array([-w - 1, -w, -w + 1, -1, 1, w - 1, w, w + 1])
    steps = 0.5 * np.array([diagonal, res, diagonal, res, res, diagonal, res, diagonal])
    width = 0.99 * res
    ring = math.ceil(diagonal * top / width) + 2
    head = np.full(ring, -1, dtype=np.int64)
    # A cell is queued again whenever its cost drops; stale entries are skipped when taken.
    size = 8 * ny * nx + len(si)
    cells, keys, nexts = np.empty(size, dtype=np.int64), np.empty(size), np.empty(size, dtype=np.int64)
    used = 0
    for s in range(len(si)):
        start = (si[s] + 1) * w + sj[s] + 1
        if cost[start] == 0.0:
            continue
        cost[start] = 0.0
        cells[used], keys[used], nexts[used], head[0] = start, 0.0, head[0], used
        used += 1
    queued, bucket = used, 0
    while queued > 0:
        slot = bucket % ring
        while head[slot] >= 0:
            entry = head[slot]
            head[slot] = nexts[entry]
            queued -= 1
            c, k = keys[entry], cells[entry]
            if c > cost[k]:
                continue
            here = pad[k]
            for n in range(8):
                m = k + offsets[n]
                there = pad[m]
                if there == np.inf:
                    continue
                nc = c + steps[n] * (there + here)
                if nc < cost[m]:
                    cost[m] = nc
                    target = math.floor(nc / width) % ring
                    cells[used], keys[used], nexts[used] = m, nc, head[target]
                    head[target] = used
                    used += 1
                    queued += 1
        bucket += 1
    field[:, :] = np.inf
    for i in range(ny):
        for j in range(nx):
            field[i, j] = cost[(i + 1) * w + j + 1]


@njit(cache=True)
def _guide(cost, shape, res, pose, goal, lookahead, out):  # pragma: no cover - compiled
    for e in range(out.shape[0]):
        ny, nx = shape[e, 0], shape[e, 1]
        x, y, yaw = pose[e, 0], pose[e, 1], pose[e, 2]
        straight = max(math.hypot(goal[e, 0] - x, goal[e, 1] - y), res)
        i = min(max(math.floor(y / res), 0), ny - 1)
        j = min(max(math.floor(x / res), 0), nx - 1)
        field = cost[e]
        # From a cell the plan cannot use (beside an obstacle, in the edge margin), the route starts at the
        # passable cell nearby that is cheapest to reach the goal through.
        travelled = 0.0
        if not math.isfinite(field[i, j]):
            span = math.ceil(lookahead / res)
            best, bi, bj = np.inf, -1, -1
            for a in range(max(0, i - span), min(ny, i + span + 1)):
                for b in range(max(0, j - span), min(nx, j + span + 1)):
                    d = res * math.hypot(a - i, b - j)
                    if d <= lookahead and field[a, b] + d < best:
                        best, bi, bj = field[a, b] + d, a, b
            if bi < 0:  # no route from here: point at the goal
                bearing = math.atan2(goal[e, 1] - y, goal[e, 0] - x) - yaw
                out[e, 0], out[e, 1], out[e, 2] = math.sin(bearing), math.cos(bearing), 1.0
                continue
            travelled = res * math.hypot(bi - i, bj - j)
            i, j = bi, bj
        total = field[i, j] + travelled
        # Steepest descent of the cost to the goal, until `lookahead` metres along or at the goal.
        while travelled < lookahead and field[i, j] > 0.0:
            best, bi, bj = field[i, j], -1, -1
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    a, b = i + di, j + dj
                    if 0 <= a < ny and 0 <= b < nx and field[a, b] < best:
                        best, bi, bj = field[a, b], a, b
            if bi < 0:
                break
            travelled += res * math.hypot(bi - i, bj - j)
            i, j = bi, bj
        bearing = math.atan2((i + 0.5) * res - y, (j + 0.5) * res - x) - yaw
        out[e, 0], out[e, 1] = math.sin(bearing), math.cos(bearing)
        out[e, 2] = min(max(total / straight - 1.0, 0.0), 1.0)
