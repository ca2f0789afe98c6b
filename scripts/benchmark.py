"""Steps per second of SparusMSIS-v0 beside BipedalWalker-v3 and beside the floor it can approach.

Run in one process, one after the other, so the figures are comparable:

    python scripts/benchmark.py --seconds 20

* ``SparusMSIS-v0``: ``gym.make`` with the default config (rocks or columns each episode), uniform
  random actions, resets included (map generation is part of the cost of an episode).
* ``BipedalWalker-v3``: the nearest standard peer, a Box2D world with a 10-ray lidar (needs ``box2d``:
  ``pip install "sparus-gym[bench]"``).
* floor: what every SparusMSIS step must do at least — the pymunk steps of one control period plus
  the ray casts of the pings that fall in it (our batched numpy caster, and pymunk's own segment
  queries for comparison), on the same maps.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import pymunk

import sparus_gym
from sparus_gym.config import make_config
from sparus_gym.geometry import ObstacleSet
from sparus_gym.maps import generate_map
from sparus_gym.world import World


def steps_per_second(env_id: str, seconds: float, seed: int = 0, **kwargs) -> tuple[float, int]:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    n, episodes = 0, 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            n += 1
            if terminated or truncated:
                env.reset()
                episodes += 1
    return n / (time.perf_counter() - start), episodes


def floor(seconds: float, seed: int = 0) -> tuple[float, float]:
    """Per control period: the pymunk steps plus the rays of its pings, with our caster and with pymunk."""
    c = make_config()
    rng = np.random.default_rng(seed)
    maps = [generate_map(family, seed + i) for i, family in enumerate(("rocks", "columns") * 5)]
    pings = c.control_period / c.sonar.ping_period
    k = c.sonar.sub_rays
    offsets = np.radians(np.linspace(-c.sonar.beam_width / 2, c.sonar.beam_width / 2, k))
    results = []
    for caster in ("numpy", "pymunk"):
        n = 0
        start = time.perf_counter()
        while time.perf_counter() - start < seconds / 2:
            m = maps[n // 200 % len(maps)]
            if n % 200 == 0:
                world = World(m, c.vehicle, (m.start.x, m.start.y, m.start.heading))
                obstacles = ObstacleSet(m)
                head = 0.0
            for _ in range(c.substeps):
                world.step(c.physics_period, 0.5, 0.0, 0.0)
            x, y, yaw = world.pose
            n_pings = int(pings) + (rng.random() < pings % 1)
            bearings = yaw + np.radians(1.8) * (head + np.arange(n_pings))
            head = (head + n_pings) % 60
            origins = np.tile([x, y], (n_pings, 1))
            if caster == "numpy":
                obstacles.cast(origins, bearings, offsets, c.sonar.range)
            else:
                rays = (bearings[:, None] + offsets).ravel()
                ends = np.stack([x + c.sonar.range * np.cos(rays), y + c.sonar.range * np.sin(rays)], 1)
                for end in ends.tolist():
                    world.space.segment_query((x, y), end, 0.0, pymunk.ShapeFilter())
            n += 1
        results.append(n / (time.perf_counter() - start))
    return results[0], results[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="time spent on each env (default: 20)")
    args = parser.parse_args()
    sparus, sparus_eps = steps_per_second("SparusMSIS-v0", args.seconds)
    biped, biped_eps = steps_per_second("BipedalWalker-v3", args.seconds)
    numpy_floor, pymunk_floor = floor(args.seconds)
    print(f"sparus-gym {sparus_gym.__version__}, {args.seconds:g} s per measurement, one process\n")
    print(f"{'what':58s} {'steps/s':>9s} {'vs BipedalWalker':>17s}")
    rows = [
        (f"SparusMSIS-v0 (default config, random actions, {sparus_eps} resets)", sparus),
        (f"BipedalWalker-v3 (random actions, {biped_eps} resets)", biped),
        ("floor: pymunk steps + ray casts (numpy caster)", numpy_floor),
        ("floor: pymunk steps + ray casts (pymunk segment queries)", pymunk_floor),
    ]
    for name, value in rows:
        print(f"{name:58s} {value:9.0f} {value / biped:16.2f}x")
    print(f"\nSparusMSIS-v0 reaches {sparus / numpy_floor:.0%} of its floor (numpy caster).")


if __name__ == "__main__":
    main()
