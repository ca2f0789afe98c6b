"""The route planned on the occupancy grid (``sectors-route``) against hand-computed costs and an
independent Dijkstra (scipy's)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from test_observation import one_ping, paint

from sparus_gym.config import ConfigError, ObservationConfig, make_config
from sparus_gym.envs.sparus_msis import SparusMSISEnv
from sparus_gym.evaluation.models import obs_mode_of
from sparus_gym.maps.paths import cheapest_path, grid_graph
from sparus_gym.planning.route import (
    ROUTE_FIELDS,
    RoutePlanner,
    cheapest_cells,
    distance_field,
    inflation_cost,
    navfn_weight,
    plan_passable,
)
from sparus_gym.sim.memory import FREE, OCCUPIED, OccupancyGrid

AREA = (20.0, 10.0)  # 20 x 10 cells of 1 m


def planner(grid: OccupancyGrid, goal, **route) -> RoutePlanner:
    config = ObservationConfig(**{f"route_{k}": v for k, v in route.items()})
    p = RoutePlanner(config, grid.resolution)
    p.reset(0, grid, np.array([goal]))
    return p


def empty_grid() -> OccupancyGrid:
    grid = OccupancyGrid(1.0)
    grid.reset(0, AREA)
    return grid


def weight(d: float, inscribed=0.45, inflation=2.5, k=3.0) -> float:
    """navfn's cost per metre of a cell ``d`` metres from an occupied one."""
    return 1.0 + 0.016 * math.floor(252 * math.exp(-k * (d - inscribed))) if d <= inflation else 1.0


def guide(p: RoutePlanner, grid: OccupancyGrid, pose, goal) -> np.ndarray:
    out = np.empty((1, len(ROUTE_FIELDS)))
    return p.guide(np.array([pose]), np.array([goal]), grid.shape, out)[0]


def test_on_an_empty_grid_the_cost_is_the_8_connected_distance_and_the_edge_margin_is_impassable():
    grid = empty_grid()
    p = planner(grid, (15.5, 5.5, 1.0), edge_margin=1.0)
    field = p.cost[0]
    assert field[5, 15] == 0.0
    assert field[5, 10] == pytest.approx(5.0)  # five cells along the row
    assert field[2, 12] == pytest.approx(3 * math.sqrt(2))  # three diagonal steps
    assert field[2, 10] == pytest.approx(3 * math.sqrt(2) + 2)
    # Cell centres 0.5 m from the edge lie within the 1 m margin; 1.5 m from it, outside.
    assert np.isinf(field[0]).all() and np.isinf(field[:, 0]).all() and np.isinf(field[:, -1]).all()
    assert np.isfinite(field[1:-1, 1:-1]).all()


def test_inflation_costs_and_impassable_cells_around_an_obstacle():
    grid = empty_grid()
    grid.cells[0, 4:7, 8:11] = FREE  # beams have cleared the obstacle's left side
    grid.cells[0, 5, 10] = OCCUPIED
    p = planner(grid, (10.5, 8.5, 1.0), edge_margin=0.0, unknown_distance=1.5)
    field = p.cost[0]
    assert np.isinf(field[5, 10])  # the occupied cell itself, within the inscribed radius
    # Goal cell (8, 10) lies 3 m from the obstacle: weight 1. One step down, (7, 10) is 2 m from it and
    # unknown, beyond the 1.5 m of the unknown rule: passable, at its inflation cost.
    assert weight(2.0) == pytest.approx(1.032) and weight(1.0) == pytest.approx(1.768)
    assert field[7, 10] == pytest.approx(0.5 * (1.0 + weight(2.0)))
    # (6, 10) is 1 m from it and free: passable (the cheapest way is straight down).
    assert field[6, 10] == pytest.approx(field[7, 10] + 0.5 * (weight(2.0) + weight(1.0)))
    # 1.41 m off, diagonally: the free cell (6, 9) is passable, the unknown (6, 11) is not (a gap not
    # seen through); (7, 11), unknown but 2.24 m off, is.
    assert np.isfinite(field[6, 9]) and np.isinf(field[6, 11]) and np.isfinite(field[7, 11])


def test_the_cell_rules_the_route_shares_with_the_dwa():
    d = np.array([0.0, 0.3, 0.45, 1.0, 2.5, 2.6, np.inf])
    # 254 on the obstacle, 253 within the inscribed radius, floor(252 exp(-3 (d - 0.45))), 0 beyond 2.5 m.
    expected = [254, 253, 253, math.floor(252 * math.exp(-3 * 0.55)), math.floor(252 * math.exp(-3 * 2.05)), 0, 0]
    assert inflation_cost(d, 0.45, 2.5, 3.0).tolist() == expected
    assert navfn_weight(np.array([0.0, 50.0, 252.0])).tolist() == pytest.approx([1.0, 1.8, 5.032])
    unknown = np.ones_like(d, dtype=bool)
    assert plan_passable(d, ~unknown, 0.45, 1.5).tolist() == [False, False, False, True, True, True, True]
    assert plan_passable(d, unknown, 0.45, 1.5).tolist() == [False, False, False, False, True, True, True]
    # An infinite distance forbids every unknown cell, seen obstacles nearby or not (the DWA's
    # unknown: forbidden).
    assert not plan_passable(d, unknown, 0.45, np.inf).any()


def test_the_field_is_the_cheapest_cost_to_the_goal_as_an_independent_dijkstra_finds_it():
    rng = np.random.default_rng(3)
    grid = empty_grid()
    cells = grid.cells[0]
    cells[rng.random(cells.shape) < 0.35] = FREE
    cells[rng.random(cells.shape) < 0.08] = OCCUPIED
    goal = (17.5, 6.5, 1.0)
    cells[6, 17] = FREE
    p = planner(grid, goal, edge_margin=1.0)
    # The same graph built apart: cell weights from a brute-force distance to the occupied cells.
    ny, nx = cells.shape
    occupied = np.argwhere(cells == OCCUPIED)
    ii, jj = np.mgrid[0:ny, 0:nx]
    d = np.full((ny, nx), np.inf)
    for i, j in occupied:
        d = np.minimum(d, np.hypot(ii - i, jj - j))
    edge = np.minimum.reduce([ii + 0.5, ny - ii - 0.5, jj + 0.5, nx - jj - 0.5])
    w = np.vectorize(weight)(d)
    blocked = (d <= 0.45) | (edge < 1.0) | ((cells == 0) & (d <= 1.5))
    blocked[6, 17] = False
    rows, cols, costs = [], [], []
    for i in range(ny):
        for j in range(nx):
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    a, b = i + di, j + dj
                    if (di or dj) and 0 <= a < ny and 0 <= b < nx and not blocked[a, b] and not blocked[i, j]:
                        rows.append(i * nx + j)
                        cols.append(a * nx + b)
                        costs.append(math.hypot(di, dj) * 0.5 * (w[i, j] + w[a, b]))
    graph = coo_matrix((costs, (rows, cols)), shape=(ny * nx, ny * nx)).tocsr()
    expected = dijkstra(graph, indices=6 * nx + 17).reshape(ny, nx)
    assert np.isfinite(expected).sum() > 50
    np.testing.assert_allclose(p.cost[0], expected, rtol=1e-12)


def test_the_route_point_lies_along_the_route_and_its_bearing_is_from_the_heading():
    grid = empty_grid()
    goal = (15.5, 5.5, 1.0)
    p = planner(grid, goal, edge_margin=0.0, lookahead=3.0)
    # Heading along +x, 10 m short of the goal: the point 3 m along lies dead ahead; no detour.
    assert guide(p, grid, (5.5, 5.5, 0.0), goal) == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)
    # Heading +y: the route point lies to starboard.
    assert guide(p, grid, (5.5, 5.5, math.pi / 2), goal) == pytest.approx([-1.0, 0.0, 0.0], abs=1e-12)
    # A wall across the way with a gap at its top: the route turns to port, round the wall's end.
    grid.cells[0, 0:8, 10] = OCCUPIED
    p = planner(grid, goal, edge_margin=0.0, lookahead=3.0, unknown_distance=0.0)
    sin, _, detour = guide(p, grid, (5.5, 5.5, 0.0), goal)
    assert sin > 0.5 and detour == pytest.approx(p.cost[0][5, 5] / 10.0 - 1.0) and detour > 0.2
    # Closed off entirely: no route, so the goal's own bearing and a detour of 1.
    grid.cells[0, :, 10] = OCCUPIED
    p = planner(grid, goal, edge_margin=0.0)
    assert guide(p, grid, (5.5, 5.5, math.pi / 2), goal) == pytest.approx([-1.0, 0.0, 1.0], abs=1e-12)


def test_a_vehicle_on_an_impassable_cell_joins_the_route_at_the_cheapest_cell_nearby():
    grid = empty_grid()
    grid.cells[0, 5, 6] = OCCUPIED  # the vehicle's cell (5, 5) lies 1 m away, within the inflation
    goal = (15.5, 5.5, 1.0)
    p = planner(grid, goal, edge_margin=0.0, inscribed_radius=1.2, unknown_distance=0.0)
    assert np.isinf(p.cost[0][5, 5])
    _, cos, detour = guide(p, grid, (5.5, 5.5, 0.0), goal)
    assert cos > 0 and 0.0 <= detour < 1.0  # a route, not the no-route fallback


def test_an_env_replans_only_when_its_grid_changed_and_the_period_has_passed():
    grid = empty_grid()
    p = planner(grid, (15.5, 5.5, 1.0), period=2.0)
    goal, live = np.array([(15.5, 5.5, 1.0)]), np.array([True])
    before = p.cost.copy()
    grid.cells[0, 5, 10] = OCCUPIED  # an edit the grid's painting would count
    p.update(grid, goal, np.array([1.0]), live)
    assert p.plan_time[0] == 0.0  # nothing counted, and too early anyway
    p.update(grid, goal, np.array([2.0]), live)
    assert p.plan_time[0] == 0.0 and (p.cost == before).all()  # the grid's count did not change
    grid.changes[0] += 1
    p.update(grid, goal, np.array([1.5]), live)
    assert p.plan_time[0] == 0.0  # changed, but 1.5 s after the last plan
    p.update(grid, goal, np.array([2.0]), np.array([False]))
    assert p.plan_time[0] == 0.0  # not live
    p.update(grid, goal, np.array([2.0]), live)
    assert p.plan_time[0] == 2.0 and np.isinf(p.cost[0][5, 10])


def test_the_grid_counts_the_cells_whose_state_a_ping_changes():
    grid = OccupancyGrid(1.0)
    grid.reset(0, (120.0, 60.0))
    start = int(grid.changes[0])
    paint(grid, one_ping((10.5, 20.5, 0.0), 0.0, 19))  # clears cells 10 to 19 of row 20, marks cell 20
    assert grid.changes[0] - start == 11
    paint(grid, one_ping((10.5, 20.5, 0.0), 0.0, 19))
    assert grid.changes[0] - start == 11  # the same beam again changes nothing


def test_the_sectors_route_mode_end_to_end():
    env = SparusMSISEnv(map="columns", obs_mode="sectors-route")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs) and obs_mode_of(env.observation_space) == "sectors-route"
    assert set(obs) == {"sectors", "nav", "route"} and obs["nav"].shape == (12,)
    # At the start nothing is known: the route leads straight at the goal.
    goal_bearing = math.atan2(obs["nav"][1], obs["nav"][2])
    assert math.atan2(obs["route"][0], obs["route"][1]) == pytest.approx(goal_bearing, abs=0.15)
    for _ in range(20):
        obs, *_ = env.step(np.array([1.0, 0.0]))
        assert env.observation_space.contains(obs)
    assert env.sim.route is not None and env.sim.route.plan_time[0] > 0  # replanned as the sonar painted


def test_route_settings_are_checked():
    with pytest.raises(ConfigError, match=r"route_inscribed_radius .* must be less than route_inflation_radius"):
        make_config(observation={"route_inscribed_radius": 3.0})
    with pytest.raises(ConfigError, match=r"observation\.route_lookahead must be a positive"):
        make_config(observation={"route_lookahead": 0.0})


def test_a_larger_area_in_one_env_keeps_the_other_envs_routes():
    grid = OccupancyGrid(1.0, n=2)
    grid.reset(0, AREA)
    grid.reset(1, AREA)
    goal = np.array([(15.5, 5.5, 1.0), (15.5, 5.5, 1.0)])
    p = RoutePlanner(ObservationConfig(), 1.0, n=2)
    p.reset(0, grid, goal)
    p.reset(1, grid, goal)
    before = p.cost[0].copy()
    grid.reset(1, (40.0, 30.0))  # env 1 starts an episode on a larger area: the grid grows
    goal[1] = (35.5, 25.5, 1.0)
    p.reset(1, grid, goal)
    assert p.cost.shape == (2, 30, 40)
    np.testing.assert_array_equal(p.cost[0, :10, :20], before)
    assert np.isinf(p.cost[0, 10:]).all() and np.isinf(p.cost[0, :, 20:]).all()
    assert p.cost[1, 25, 35] == 0.0 and np.isfinite(p.cost[1, 5, 5])


def random_passable(rng: np.random.Generator, shape=(30, 40), blocked=0.25) -> np.ndarray:
    return rng.random(shape) >= blocked


@pytest.mark.parametrize("seed", range(4))
def test_distance_field_from_several_sources_is_scipys_dijkstra_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    passable = random_passable(rng)
    rows, cols = np.nonzero(passable)
    pick = rng.choice(len(rows), 5, replace=False)
    field = distance_field(passable, rows[pick], cols[pick], 0.25)
    nx = passable.shape[1]
    expected = dijkstra(grid_graph(passable, 0.25), directed=False, indices=rows[pick] * nx + cols[pick],
                        min_only=True).reshape(passable.shape)
    assert np.isfinite(expected).sum() > 200 and np.isinf(expected).any()
    np.testing.assert_array_equal(field, expected)


def test_distance_field_on_an_open_grid_is_the_octile_distance():
    field = distance_field(np.ones((5, 7), dtype=bool), np.array([2]), np.array([1]), 0.5)
    # Cell (4, 6) is 2 rows and 5 columns away: 2 diagonal steps and 3 straight ones of 0.5 m.
    assert field[4, 6] == pytest.approx(0.5 * (2 * math.sqrt(2) + 3))
    assert field[2, 1] == 0.0


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("weights", ["navfn", "uniform"])
def test_cheapest_cells_is_scipys_cheapest_path_with_its_predecessors(seed, weights):
    rng = np.random.default_rng(seed)
    passable = random_passable(rng, blocked=0.2)
    # Costs as the DWA's costmap makes them: integer inflation costs, most cells far from anything (0).
    cost = np.where(rng.random(passable.shape) < 0.3, rng.integers(0, 253, passable.shape), 0)
    weight = navfn_weight(cost.astype(float)) if weights == "navfn" else np.ones(passable.shape)
    rows, cols = np.nonzero(passable)
    a, b = rng.choice(len(rows), 2, replace=False)
    start, goal = (int(rows[a]), int(cols[a])), (int(rows[b]), int(cols[b]))
    cells = cheapest_cells(np.where(passable, weight, np.inf), start, goal)
    nx = passable.shape[1]
    length, nodes = cheapest_path(grid_graph(passable, weight=weight), start[0] * nx + start[1],
                                  np.array([goal[0] * nx + goal[1]]))
    if not math.isfinite(length):
        assert cells.shape == (0, 2)
        return
    assert tuple(cells[0]) == start and tuple(cells[-1]) == goal
    steps = np.diff(cells, axis=0)
    assert np.all(np.abs(steps).max(axis=1) == 1) and passable[cells[:, 0], cells[:, 1]].all()
    w = weight[cells[:, 0], cells[:, 1]]
    cost = np.sum(np.hypot(*steps.T) * 0.5 * (w[1:] + w[:-1]))
    assert cost == pytest.approx(length, rel=1e-12)
    # It is scipy's path cell for cell back from the goal, up to a cell where two predecessors tie
    # exactly (equal costs to reach them and through them), which scipy's heap breaks its own way.
    scipy_cells = np.stack(np.divmod(nodes, nx), axis=1)
    dist = dijkstra(grid_graph(passable, weight=weight), directed=False, indices=start[0] * nx + start[1])
    dist = dist.reshape(passable.shape)
    mine, theirs = cells[::-1], scipy_cells[::-1]
    same = 0
    while same < min(len(mine), len(theirs)) and tuple(mine[same]) == tuple(theirs[same]):
        same += 1
    if same < len(mine) or len(mine) != len(theirs):
        a, b = tuple(mine[same]), tuple(theirs[same])
        assert dist[a] == dist[b], f"the paths part at {a} and {b}, which are not a tie"


def test_cheapest_cells_goes_round_a_wall_and_finds_no_way_through_a_closed_one():
    passable = np.ones((5, 5), dtype=bool)
    passable[:4, 2] = False  # a wall with a gap at the bottom row
    cells = cheapest_cells(np.where(passable, 1.0, np.inf), (0, 0), (0, 4))
    assert tuple(cells[0]) == (0, 0) and tuple(cells[-1]) == (0, 4)
    assert (cells[:, 0] == 4).any()  # through the gap
    assert np.all(np.abs(np.diff(cells, axis=0)).max(axis=1) == 1)  # 8-connected steps
    passable[4, 2] = False
    assert cheapest_cells(np.where(passable, 1.0, np.inf), (0, 0), (0, 4)).shape == (0, 2)
