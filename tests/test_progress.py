"""The progress reward's distance to the goal: straight, or geodesic through the true map."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import sparus_gym  # noqa: F401
from sparus_gym.config import ConfigError, VehicleConfig
from sparus_gym.maps import Goal, Map, Start, make_polygon
from sparus_gym.planning.progress import GEODESIC_RESOLUTION, GoalDistance, geodesic_field

HULL = VehicleConfig().hull_radius
R = GEODESIC_RESOLUTION


def _wall_map() -> Map:
    """40 x 20 m; a 1 m thick wall at x = 19.5..20.5 from y = 0 up to y = 17; start and goal either side."""
    wall = make_polygon([(19.5, 0.0), (20.5, 0.0), (20.5, 17.0), (19.5, 17.0)], height=10.0)
    return Map("wall", (40.0, 20.0), 3.0, Start(5.0, 10.0, 0.0), Goal(35.0, 10.0, 1.0), (wall,), None)


def test_on_open_water_the_field_is_the_8_connected_distance_to_the_goal_cell():
    m = Map("open", (10.0, 5.0), 3.0, Start(1.0, 1.0, 0.0), Goal(8.1, 2.6, 0.5), (), None)
    field = geodesic_field(m, HULL)
    gi, gj = math.floor(2.6 / R), math.floor(8.1 / R)  # the goal's cell: row 10, column 32
    assert field.shape == (20, 40)
    for i, j in ((gi, gj), (0, 0), (19, 39), (10, 0), (3, 30)):
        di, dj = abs(i - gi), abs(j - gj)
        octile = R * (max(di, dj) - min(di, dj) + math.sqrt(2) * min(di, dj))
        assert field[i, j] == pytest.approx(octile, rel=1e-12, abs=1e-12)


def test_the_field_goes_round_a_wall_through_its_opening():
    m = _wall_map()
    field = geodesic_field(m, HULL)
    start = field[math.floor(10.0 / R), math.floor(5.0 / R)]
    # The shortest way for the hull's centre runs over the wall's top corners, HULL above them.
    legs = 2 * math.hypot(14.5, 7.0 + HULL) + 1.0
    assert legs - 2 * R <= start <= 1.0824 * legs + 2 * R  # 8-connected legs are up to 8.24 % longer
    assert start > 30.0 + 3.0  # the straight line is 30 m
    # Cells within the hull's radius of the wall are closed; beyond the opening every cell is open.
    assert not np.isfinite(field[math.floor(10.0 / R), math.floor(20.0 / R)])
    assert np.isfinite(field[math.floor(19.0 / R), :]).all()


def test_the_lookup_interpolates_between_open_cell_centres():
    distance = GoalDistance("geodesic", HULL, 3)
    distance.fields = np.full((3, 2, 3), np.inf)
    distance.fields[0] = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
    distance.fields[1, 0, 0] = 7.0  # one open cell among closed ones
    distance.shape[:2] = 2, 3
    x = np.array([0.25, 0.25, 0.3])
    y = np.array([0.125, 0.25, 0.3])
    previous = np.array([-1.0, -1.0, 42.0])
    out = distance.measure(x, y, previous)
    # Halfway between the centres of (0, 0) and (0, 1): their mean; among closed cells only the open
    # one counts; an env that has met no map yet keeps its previous distance.
    assert out.tolist() == [1.5, 7.0, 42.0]
    assert distance.measure(np.array([0.375, 0, 0]), np.array([0.375, 0, 0]), previous)[0] == 5.0  # a centre
    # A quarter of a cell up and three quarters across from the centre of (0, 0).
    out = distance.measure(np.array([0.3125, 0, 0]), np.array([0.1875, 0, 0]), previous)
    assert out[0] == pytest.approx(0.75 * 0.25 * 1 + 0.75 * 0.75 * 2 + 0.25 * 0.25 * 4 + 0.25 * 0.75 * 5)
    distance.fields[1, 0, 0] = np.inf
    assert distance.measure(x, y, previous)[1] == -1.0  # on closed cells only: no progress


def _drive_at_the_wall(metric: str) -> tuple[float, float, float, dict]:
    env = gym.make("SparusMSIS-v0", reward={"progress_metric": metric})
    env.reset(seed=0, options={"map": _wall_map()})
    sim = env.unwrapped.sim  # type: ignore[attr-defined]
    first = float(sim.progress_left[0])
    total = 0.0
    for _ in range(24):  # 12 s at full surge along y = 10, towards the wall
        _, _, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        total += info["reward_progress"]
        assert not terminated
    return first, total, float(sim.progress_left[0]), info


def test_geodesic_progress_pays_the_distance_made_good_along_the_path():
    first, total, last, info = _drive_at_the_wall("geodesic")
    field = geodesic_field(_wall_map(), HULL)
    i, j = math.floor(10.0 / R - 0.5), math.floor(5.0 / R - 0.5)  # the start lies on four cell corners
    assert first == pytest.approx(field[i : i + 2, j : j + 2].mean(), rel=1e-12)
    assert total == pytest.approx(first - last, abs=1e-9)  # a potential's differences sum up
    straight_first, straight_total, straight_last, straight_info = _drive_at_the_wall("straight")
    assert np.array_equal(straight_info["pose"], info["pose"])  # the reward changes nothing else
    assert straight_first == pytest.approx(30.0) and straight_total == pytest.approx(30.0 - straight_last)
    x = info["pose"][0]
    assert 14.0 < x < 17.0
    # Heading at the wall gains (x - 5) straight, but only what the legs over the wall's top lose.
    legs = math.hypot(19.5 - 5.0, 7.0 + HULL) - math.hypot(19.5 - x, 7.0 + HULL)
    assert straight_total == pytest.approx(x - 5.0, abs=0.05)
    assert total == pytest.approx(legs, abs=0.6)
    assert total < straight_total - 1.5


def test_an_unknown_progress_metric_is_rejected():
    message = r"reward\.progress_metric must be one of \['straight', 'geodesic'\], got 'road'"
    with pytest.raises(ConfigError, match=message):
        gym.make("SparusMSIS-v0", reward={"progress_metric": "road"})
