"""Observation types declare what they need of the simulation, which builds only that."""

from __future__ import annotations

import numpy as np
import pytest

from sparus_gym.config import OBS_MODES, make_config
from sparus_gym.envs.observation import (
    DRIFT_FIELDS,
    NAV_FIELDS,
    OBSERVATION_TYPES,
    CostmapDriftObservation,
    DictObservation,
    Needs,
    RouteArcsObservation,
    make_observation,
)
from sparus_gym.envs.simulation import Simulation
from sparus_gym.planning.route import RoutePlanner
from sparus_gym.sim.memory import OccupancyGrid
from sparus_gym.sim.navigation import CurrentEstimator

#: What each mode's type needs: the occupancy grid, the route planned on it, the current's estimate.
NEEDS = {
    "sectors": Needs(),
    "image": Needs(),
    "dict": Needs(),
    "costmap": Needs(grid=True),
    "costmap-drift": Needs(grid=True, drift=True),
    "sectors-route": Needs(grid=True, route=True, drift=True),
    "sectors-route-arcs": Needs(grid=True, route=True, drift=True),
}


def test_every_obs_mode_names_one_type_in_the_configs_order():
    assert tuple(OBSERVATION_TYPES) == OBS_MODES == tuple(NEEDS)


@pytest.mark.parametrize("mode", OBS_MODES)
def test_the_simulation_builds_what_the_type_needs_and_nothing_else(mode):
    config = make_config(obs_mode=mode)
    kind = OBSERVATION_TYPES[mode]
    assert kind.needs == NEEDS[mode]
    assert type(make_observation(config, 8)) is kind
    sim = Simulation(config, 2)
    assert isinstance(sim.observation, kind)
    assert isinstance(sim.occupancy, OccupancyGrid) == kind.needs.grid
    assert isinstance(sim.route, RoutePlanner) == kind.needs.route
    assert isinstance(sim.drift, CurrentEstimator) == kind.needs.drift
    snap = sim.snapshot()
    assert (snap.occupancy is not None, snap.route is not None, snap.current_est is not None) == (
        kind.needs.grid, kind.needs.route, kind.needs.drift)


def test_a_route_is_planned_on_the_grid():
    with pytest.raises(ValueError, match="the route is planned on the occupancy grid"):
        Needs(route=True)


def test_the_drift_and_arc_types_extend_their_bases_layouts():
    drift = CostmapDriftObservation(make_config(obs_mode="costmap-drift")).space()
    assert drift["nav"].shape == (len(NAV_FIELDS) + len(DRIFT_FIELDS),)
    arcs = RouteArcsObservation(make_config(obs_mode="sectors-route-arcs")).space()
    assert set(arcs) == {"sectors", "nav", "route", "arcs"} and arcs["arcs"].shape == (9,)
    assert DictObservation.make(make_config(obs_mode="dict"), 5).space()["beams"].shape[0] == 5


def test_a_residual_action_mode_wraps_the_type_and_keeps_its_needs():
    sim = Simulation(make_config(obs_mode="costmap", action_mode="dwa-residual"), 1)
    assert sim.occupancy is not None and sim.route is None and sim.drift is None
    sim.reset(0, np.random.default_rng(0))
    obs = sim.observe()
    assert set(obs) == {"costmap", "nav", "assist"}
