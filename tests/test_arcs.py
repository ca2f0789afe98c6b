"""The fan of arcs (``sectors-route-arcs``) against hand-computed free lengths."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from sparus_gym.config import ConfigError, ObservationConfig, make_config
from sparus_gym.evaluation.models import obs_mode_of
from sparus_gym.planning.arcs import Arcs
from sparus_gym.sim.memory import OCCUPIED, OccupancyGrid

AREA = (30.0, 30.0)  # 30 x 30 cells of 1 m
# Samples every 0.25 s over 6 s: 24; blocked within 0.7 m of an occupied cell's centre.
SAMPLES = 24


def fan(grid: OccupancyGrid, pose, surge=1.0, current=(0.0, 0.0), **arc) -> np.ndarray:
    arcs = Arcs(ObservationConfig(**{f"arc_{k}": v for k, v in arc.items()}), max_yaw_rate=0.5)
    out = np.empty((1, arcs.count), dtype=np.float32)
    return arcs.observe(grid, np.array([AREA]), np.array([pose]), np.array([surge]), np.array([current]), out)[0]


def grid_with(cells=()) -> OccupancyGrid:
    grid = OccupancyGrid(1.0)
    grid.reset(0, AREA)
    for i, j in cells:
        grid.cells[0, i, j] = OCCUPIED
    return grid


def test_an_empty_grid_leaves_every_arc_free():
    assert fan(grid_with(), (10.5, 10.5, 0.0)).tolist() == [1.0] * 9


def test_a_wall_ahead_blocks_the_straight_arc_where_it_comes_within_the_clearance():
    # Wall cells centred on x = 13.5; from x = 10.5 at 1 m/s the samples lie at 10.5 + 0.25 k, and
    # the first within 0.7 m (x >= 12.8) is k = 10 (x = 13.0): 9 of 24 samples are free.
    arcs = fan(grid_with((i, 13) for i in range(30)), (10.5, 10.5, 0.0))
    assert arcs[4] == pytest.approx(9 / SAMPLES)
    # The full-port arc (0.5 rad/s at 1 m/s: a 2 m radius about (10.5, 12.5)) reaches x = 12.5 at
    # most, 1 m from the wall's centres: free; so is the full-starboard one. The fan is symmetric, and
    # the tighter the turn, the further it gets.
    assert arcs[0] == arcs[8] == 1.0
    assert arcs.tolist() == arcs[::-1].tolist() and (np.diff(arcs[4:]) >= 0).all() and arcs[7] > arcs[4]


def test_the_current_drifts_the_arcs():
    # A row of cells centred on y = 13.5; a current of 0.5 m/s to +y drifts the straight arc from
    # y = 10.5 into the clearance (y >= 12.8) at t = 4.75 s, the 19th sample: 18 free.
    grid = grid_with((13, j) for j in range(30))
    assert fan(grid, (5.5, 10.5, 0.0))[4] == 1.0
    assert fan(grid, (5.5, 10.5, 0.0), current=(0.0, 0.5))[4] == pytest.approx(18 / SAMPLES)


def test_leaving_the_area_blocks_an_arc_and_slow_arcs_hold_the_slowest_speed():
    # Heading to x = 0 from x = 2.1: at 1 m/s the sample at t = 2.25 s lies at -0.15 m: 8 free.
    assert fan(grid_with(), (2.1, 15.0, np.pi))[4] == pytest.approx(8 / SAMPLES)
    # At rest the arcs hold 0.3 m/s: 1.8 m in 6 s, all inside.
    assert fan(grid_with(), (2.1, 15.0, np.pi), surge=0.0)[4] == 1.0


@pytest.mark.parametrize("bad", [{"arc_count": 1}, {"arc_count": 2.5}, {"arc_horizon": 0.0},
                                 {"arc_step": 7.0}, {"arc_clearance": -1.0}, {"arc_min_speed": float("nan")}])
def test_arc_settings_are_checked(bad):
    with pytest.raises(ConfigError, match="arc_"):
        make_config({"observation": bad})


def test_the_mode_end_to_end():
    env = gym.make("SparusMSIS-v0", obs_mode="sectors-route-arcs", map="columns",
                   config={"observation": {"arc_count": 5}})
    assert obs_mode_of(env.observation_space) == "sectors-route-arcs"
    obs, _ = env.reset(seed=2)
    assert obs["arcs"].shape == (5,) and set(obs) == {"sectors", "nav", "route", "arcs"}
    seen = []
    for _ in range(200):  # straight on at the columns until the arcs see them
        obs, _, terminated, truncated, _ = env.step(np.array([0.6, 0.0], dtype=np.float32))
        assert env.observation_space.contains(obs)
        seen.append(obs["arcs"].min())
        if terminated or truncated:
            break
    assert seen[0] == 1.0 and min(seen) < 1.0
    env.close()
