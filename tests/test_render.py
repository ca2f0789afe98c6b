"""Tests of the pygame renderer, offscreen and in a (dummy) window."""

from __future__ import annotations

import os
import sys

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # before pygame opens a display

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import DependencyNotInstalled

from sparus_gym.envs.render import COLOURS, SIZE, Renderer
from sparus_gym.maps import Circle, Goal, Map, Start

pytest.importorskip("pygame")


def _two_obstacle_map() -> Map:
    """A tiny map with one collidable and one low column, behind the start so the sonar fan misses them."""
    return Map(
        name="two-columns",
        size=(60.0, 30.0),
        altitude=4.0,
        start=Start(x=30.0, y=15.0, heading=0.0),
        goal=Goal(x=55.0, y=15.0, radius=2.0),
        obstacles=(Circle(x=10.0, y=20.0, radius=2.0, height=10.0), Circle(x=10.0, y=8.0, radius=2.0, height=1.0)),
    )


@pytest.fixture
def env():
    env = gym.make("SparusMSIS-v0", render_mode="rgb_array", map="columns")
    yield env
    env.close()


def test_rgb_array_frame(env):
    env.reset(seed=3)
    for _ in range(20):
        env.step(np.array([1.0, 0.0], dtype=np.float32))
    frame = env.render()
    assert frame.shape == (SIZE[1], SIZE[0], 3)
    assert frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 20
    x, y, _ = env.unwrapped.sim.world.pose(0)
    col, row = env.unwrapped.renderer.to_pixel(x, y)
    assert tuple(frame[row, col]) == COLOURS["hull"]


def test_collidable_and_low_obstacles_look_different(env):
    env.reset(seed=0, options={"map": _two_obstacle_map()})
    frame = env.render()
    renderer = env.unwrapped.renderer
    solid, low = env.unwrapped.map.obstacles
    assert env.unwrapped.map.collidable(solid, env.unwrapped.config.vehicle.hull_radius)
    assert not env.unwrapped.map.collidable(low, env.unwrapped.config.vehicle.hull_radius)
    solid_colour = tuple(frame[renderer.to_pixel(solid.x, solid.y)[::-1]])
    low_colour = tuple(frame[renderer.to_pixel(low.x, low.y)[::-1]])
    seabed_colour = tuple(frame[renderer.to_pixel(12.5, 14.0)[::-1]])  # between the two, off the grid lines
    assert solid_colour == COLOURS["obstacle"]
    assert low_colour not in (solid_colour, seabed_colour)


def test_frame_size_is_fixed_across_maps(env):
    env.reset(seed=0)
    first = env.render()
    env.reset(seed=0, options={"map": _two_obstacle_map()})
    assert env.render().shape == first.shape


def test_human_mode_returns_none():
    env = gym.make("SparusMSIS-v0", render_mode="human", map="columns")
    env.reset(seed=1)
    env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert env.render() is None
    env.close()


def test_missing_pygame_is_reported(monkeypatch):
    monkeypatch.setitem(sys.modules, "pygame", None)  # makes `import pygame` raise ImportError
    with pytest.raises(DependencyNotInstalled, match="sparus-gym\\[render\\]"):
        Renderer(gym.make("SparusMSIS-v0").unwrapped.config, human=False, fps=10)


def test_sonar_fan_puts_a_cell_where_the_beam_points(env):
    env.reset(seed=0)
    u = env.unwrapped
    u.sim.image[:] = 0
    blank = env.render().astype(int)
    position, bin_ = len(u.sim.head_positions) // 3, 40
    u.sim.image[0, position, bin_] = 255
    frame = env.render().astype(int)
    x, y, yaw = u.sim.world.pose(0)
    bearing = yaw + u.sim.head_positions[position]
    reach = (bin_ + 0.5) * u.config.sonar.bin_length
    mount = u.config.vehicle.sonar_mount
    expected = u.renderer.to_pixel(
        x + mount * np.cos(yaw) + reach * np.cos(bearing), y + mount * np.sin(yaw) + reach * np.sin(bearing)
    )
    map_right = u.renderer.to_pixel(*u.map.size)[0]  # leave out the panel, whose bow-up display changes too
    rows, cols = np.nonzero(np.abs(frame - blank).sum(axis=2)[:, :map_right] > 100)
    assert len(rows) > 0
    assert abs(cols.mean() - expected[0]) < 2 and abs(rows.mean() - expected[1]) < 2
