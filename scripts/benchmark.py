"""Throughput of SparusMSIS-v0: single env, native vector env, BipedalWalker-v3, the floor, resets, training.

Everything runs in this one process, one measurement after the other, so the figures compare:

    python scripts/benchmark.py --seconds 10

* single env: ``gym.make("SparusMSIS-v0")`` with the default config (a map family drawn each
  episode), uniform random actions, resets included.
* vector env: ``gym.make_vec("SparusMSIS-v0", num_envs=N)`` (the native vector env), same actions.
* other observation modes (``--modes``): the single env and the vector env at N = 64 in each.
* ``BipedalWalker-v3``: the nearest standard peer, a Box2D world with a 10-ray lidar (``box2d``:
  ``pip install "sparus-gym[bench]"``), run before and after the single env; ratios are to the mean.
* floor: what every step must do however it is written, batched as the vector env at N = 64 runs
  it: the physics substeps (controller, vehicle, hull motion with pymunk near obstacles, dead
  reckoning), the ray casts of the pings that fall in the step, and the clearance query. No
  intensities, detection, memory, observation or random speckle.
* reset: one env's reset (map drawn, its obstacle arrays, a fresh pymunk space), for a new map and
  for a map met before (the evaluation suites reuse theirs).
* training: ``sparus-gym train --config mixed`` for ``--train-steps`` steps, no validation or
  checkpoints in between, with the config's 64 batched envs, and with 8 ``subproc`` envs of 256 steps
  per update (one process per env, the setting the batched env is compared with; 2048 steps per update
  either way). Timed from the call, so model creation and worker start-up count.
"""

from __future__ import annotations

import argparse
import platform
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

import sparus_gym
from sparus_gym.config import OBS_MODES, make_config
from sparus_gym.envs.simulation import CLEARANCE_CAP, Simulation, _ping_poses


def single(env_id: str, seconds: float, seed: int = 0, **kwargs: Any) -> tuple[float, int]:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    for _ in range(50):  # compile / warm up
        if any(env.step(env.action_space.sample())[2:4]):
            env.reset()
    n = episodes = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            n += 1
            if terminated or truncated:
                env.reset()
                episodes += 1
    return n / (time.perf_counter() - start), episodes


def vector(num_envs: int, seconds: float, seed: int = 0, **kwargs: Any) -> float:
    envs = gym.make_vec("SparusMSIS-v0", num_envs=num_envs, **kwargs)
    envs.reset(seed=seed)
    envs.action_space.seed(seed)
    actions = [envs.action_space.sample() for _ in range(64)]
    for a in actions[:10]:
        envs.step(a)
    n = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        envs.step(actions[n % len(actions)])
        n += 1
    return n * num_envs / (time.perf_counter() - start)


def floor(seconds: float, num_envs: int = 64, seed: int = 0) -> tuple[float, float]:
    """Env-steps per second of the physics, ray casts and clearance alone; and the share of physics
    steps that needed pymunk."""
    sim = Simulation(make_config(), num_envs)
    rngs = [np.random.default_rng(seed + i) for i in range(num_envs)]
    for i, rng in enumerate(rngs):
        sim.reset(i, rng)
    c = sim.config
    k = len(sim.sonar.offsets)
    live = np.ones(num_envs, dtype=np.bool_)
    rng = np.random.default_rng(seed)
    n = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        actions = rng.uniform(-1, 1, (num_envs, 2))
        uniforms = rng.random((num_envs, 2 + 2 * c.substeps))  # the current's and the DVL's innovations
        collided, outside = sim._simulate(actions, live, uniforms)
        env, t, position, _ = sim.schedule.take(sim.time)
        _, origins, _, bearing = _ping_poses(t, env, position, sim.head_positions, sim._step_start, sim.ticks,
                                             c.physics_period, sim._poses, sim.mount)
        angles = bearing[:, None] + sim.sonar.offsets
        sim.obstacles.cast(np.repeat(env, k), np.repeat(origins[:, 0], k), np.repeat(origins[:, 1], k),
                           angles.ravel(), c.sonar.range)
        sim.clearance = sim.world.clearance(sim.obstacles, CLEARANCE_CAP)
        n += 1
        for i in np.flatnonzero(collided | outside | (sim.ticks > 2400)).tolist():
            sim.reset(i, rngs[i])
    rate = n * num_envs / (time.perf_counter() - start)
    pymunk, free = (int(v) for v in sim.world.steps)
    return rate, pymunk / max(pymunk + free, 1)


def reset_cost(resets: int = 200, seed: int = 0) -> tuple[float, float]:
    """Milliseconds per reset: new maps (training), then the same maps again (evaluation suites)."""
    sim = Simulation(make_config(), 1)
    out = []
    for _ in range(2):
        start = time.perf_counter()
        for k in range(resets):
            sim.reset(0, np.random.default_rng(seed + k))
        out.append((time.perf_counter() - start) / resets * 1e3)
    return out[0], out[1]


def training(steps: int, vec_env: str) -> float:
    from sparus_gym.training.config import load_train_config
    from sparus_gym.training.run import train

    data = load_train_config("mixed", total_timesteps=steps).to_dict()
    data["eval"]["freq"] = data["checkpoint_freq"] = 10 * steps  # none within the run
    if vec_env != "batched":  # one process per env: 8 env processes, 256 steps each per update
        data.update(vec_env=vec_env, workers=1, n_envs=8)
        data["hyperparams"]["n_steps"] = 256
    with tempfile.TemporaryDirectory() as tmp:
        file = Path(tmp) / "config.yaml"
        file.write_text(yaml.safe_dump(data))
        cfg = load_train_config(file)
        start = time.perf_counter()
        train(cfg, Path(tmp) / "run")
        return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="time spent on each env measurement (default 10)")
    parser.add_argument("--train-steps", type=int, default=60_000, help="env steps of each training run (0: skip)")
    parser.add_argument("--modes", nargs="*", default=[], choices=[m for m in OBS_MODES if m != "sectors"],
                        help="other observation modes to measure, single env and N = 64")
    args = parser.parse_args()
    rows: list[tuple[str, float]] = []
    # The machine's speed drifts over minutes: BipedalWalker runs before and after the single env, and
    # the ratios are to the mean of the two.
    biped_before, biped_eps = single("BipedalWalker-v3", args.seconds)
    sparus, sparus_eps = single("SparusMSIS-v0", args.seconds)
    biped_after, _ = single("BipedalWalker-v3", args.seconds)
    biped = (biped_before + biped_after) / 2
    rows.append((f"BipedalWalker-v3 (random actions, {biped_eps} resets; {biped_before:.0f} before, "
                 f"{biped_after:.0f} after)", biped))
    rows.append((f"SparusMSIS-v0 single env (default config, random actions, {sparus_eps} resets)", sparus))
    for n in (1, 16, 64, 256):
        rows.append((f"SparusMSIS-v0 vector env, N = {n}", vector(n, args.seconds)))
    for mode in args.modes:
        rate, episodes = single("SparusMSIS-v0", args.seconds, obs_mode=mode)
        rows.append((f"SparusMSIS-v0 single env, obs_mode {mode} ({episodes} resets)", rate))
        rows.append((f"SparusMSIS-v0 vector env, N = 64, obs_mode {mode}", vector(64, args.seconds, obs_mode=mode)))
    floor_rate, pymunk_share = floor(args.seconds)
    rows.append((f"floor at N = 64: physics + ray casts + clearance ({pymunk_share:.2%} of physics steps in pymunk)",
                 floor_rate))
    if args.train_steps:
        for vec_env in ("batched", "subproc"):
            rows.append((f"sparus-gym train --config mixed, vec_env {vec_env} (env steps/s end to end)",
                         training(args.train_steps, vec_env)))
    new_map, seen_map = reset_cost()
    print(f"\nsparus-gym {sparus_gym.__version__}, Python {platform.python_version()}, one process, "
          f"{args.seconds:g} s per env measurement\n$ {' '.join([Path(sys.executable).name, *sys.argv])}\n")
    print(f"{'what':86s} {'steps/s':>9s} {'x Biped':>8s}")
    for name, value in rows:
        print(f"{name:86s} {value:9.0f} {value / biped:7.2f}x")
    print(f"\nreset: {new_map:.2f} ms with a new map, {seen_map:.2f} ms with a map met before")


if __name__ == "__main__":
    main()
