"""Scripted baselines: the predictor interface, the costmap, and the DWA stack on open and thesis maps."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from sparus_gym.baselines import BASELINES, make_baseline
from sparus_gym.baselines.costmap import FREE, LETHAL, UNKNOWN, SonarCostmap

from sparus_gym.evaluation import Target, run_episode
from sparus_gym.maps import Circle, Current, Goal, Map, Start


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_predictor_interface_single_and_batched(name):
    policy = make_baseline(name)
    env = gym.make("SparusMSIS-v0", obs_mode=policy.obs_mode, map="columns")
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs, state=None, episode_start=np.ones(1, dtype=bool), deterministic=True)
    assert action.shape == (2,) and action.dtype == np.float32 and state is None
    assert env.action_space.contains(np.clip(action, -1, 1))
    batch = {k: np.stack([v, v]) for k, v in obs.items()} if isinstance(obs, dict) else np.stack([obs, obs])
    actions, _ = policy.predict(batch, episode_start=np.array([True, True]))
    assert actions.shape == (2, 2)


@pytest.mark.parametrize("name", sorted(BASELINES))
@pytest.mark.parametrize("family", ["rocks", "columns"])
def test_every_baseline_runs_an_episode_on_both_families(name, family):
    policy = make_baseline(name)
    env = gym.make("SparusMSIS-v0", obs_mode=policy.obs_mode, map=family, max_episode_steps=60)
    result = run_episode(policy, env, name, Target("map", family), 0, 1)
    assert result.steps > 0 and result.outcome in ("success", "collision", "out_of_bounds", "timeout", "aborted")


def beam(x, y, bearing, free, valid=1.0):
    return np.array([[x, y, bearing, free, valid]])


def test_costmap_marks_inflates_and_clears():
    costmap = SonarCostmap((0.0, 0.0), (40.0, 20.0), 0.25)
    assert (costmap.state == UNKNOWN).all()
    # A beam along +x from (2, 10) with a detection at 12 m: cells before it free, the cell at it lethal.
    costmap.update(beam(2.0, 10.0, 0.0, 12.0), sonar_range=50.0)
    r, c, _ = costmap.cell(np.array([[14.0, 10.0], [8.0, 10.0], [20.0, 10.0]]))
    assert costmap.state[r[0], c[0]] == LETHAL
    assert costmap.state[r[1], c[1]] == FREE
    assert costmap.state[r[2], c[2]] == UNKNOWN  # behind the detection: not seen
    cost = costmap.inflated_cost(inscribed=0.3, inflation_radius=2.0, scaling=3.0)
    assert cost[r[0], c[0]] == 254
    # 1 m from the obstacle cell: 252 exp(-3 (1 - 0.3)) = 30.9 -> 30; beyond the radius 0.
    r1, c1, _ = costmap.cell(np.array([[14.0, 11.0], [14.0, 13.0]]))
    assert cost[r1[0], c1[0]] == math.floor(252 * math.exp(-3.0 * (1.0 - 0.3)))
    assert cost[r1[1], c1[1]] == 0
    version = costmap.version
    # A later ping sees through the cell (no echo out to the full range): the stale obstacle is
    # cleared and nothing is marked.
    costmap.update(beam(2.0, 10.0, 0.0, 50.0), sonar_range=50.0)
    assert costmap.state[r[0], c[0]] == FREE and costmap.version > version
    assert not (costmap.state == LETHAL).any()
    # An invalid (padding) row changes nothing.
    costmap.update(beam(2.0, 10.0, 0.0, 3.0, valid=0.0), sonar_range=50.0)
    assert not (costmap.state == LETHAL).any()


def open_map(*obstacles: Circle, current: float = 0.1) -> Map:
    return Map("open-test", (120.0, 60.0), 4.0, Start(5.0, 30.0, 0.0), Goal(110.0, 30.0, 2.0), obstacles,
               Current(current, math.pi / 2))


def run_on(name: str, world: Map, seed: int = 0):
    policy = make_baseline(name)
    env = gym.make("SparusMSIS-v0", obs_mode=policy.obs_mode)
    return run_episode(policy, env, name, Target("map", world.name, world), 0, seed)


def test_dwa_reaches_the_goal_on_an_open_map():
    result = run_on("dwa", open_map())
    assert result.outcome == "success"
    assert result.path_length < 1.1 * result.shortest_path


def test_dwa_avoids_a_column_that_blocks_the_straight_line_where_straight_collides():
    world = open_map(Circle(60.0, 30.0, 1.0, 10.0), current=0.0)
    assert run_on("straight", world).outcome == "collision"
    result = run_on("dwa", world)
    assert result.outcome == "success" and result.min_clearance > 0.2


@pytest.mark.parametrize("world", ["stone-field", "breakwater"])
def test_dwa_reaches_the_goal_on_the_thesis_maps(world):
    policy = make_baseline("dwa")
    env = gym.make("SparusMSIS-v0", obs_mode="dict", map=world)
    result = run_episode(policy, env, "dwa", Target("map", world), 0, 0)
    assert result.outcome == "success"
