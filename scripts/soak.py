"""Soak test of SparusMSIS-v0: many steps, resets and map families; invariants checked at every step.

    python scripts/soak.py --steps 100000

For each observation mode, the single env and the native vector env (``--num-envs``) each run
``--steps`` env steps, half the episodes on uniform random actions and half heading for the goal
(from the observation's navigation vector, with noise), the map family drawn per episode. Every
step must give an observation inside the observation space, a finite reward and reward terms that
sum to it, and no episode may run past the time limit. Memory is sampled every 10⁴ steps (resident
set size, and with ``--heap`` the Python heap through ``tracemalloc``, which slows the run several
times); the growth after the first sample is reported per 10⁴ steps. Exits with status 1 if any
invariant broke.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import tracemalloc
from typing import Any

import gymnasium as gym
import numpy as np

import sparus_gym
from sparus_gym.config import OBS_MODES
from sparus_gym.envs.observation import NAV_FIELDS
from sparus_gym.envs.sparus_msis import reward_terms

_SIN, _COS = NAV_FIELDS.index("goal_sin"), NAV_FIELDS.index("goal_cos")
_SAMPLE = 10_000


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _nav(obs: Any, n_sectors: int) -> np.ndarray:
    """Each env's navigation vectors (n, fields)."""
    return obs["nav"] if isinstance(obs, dict) else obs[..., n_sectors:]


def _actions(obs: Any, seeking: np.ndarray, rng: np.random.Generator, n_sectors: int) -> np.ndarray:
    """Random actions, or full ahead turning towards the goal with some noise where ``seeking``."""
    nav = np.atleast_2d(_nav(obs, n_sectors))
    bearing = np.arctan2(nav[:, _SIN], nav[:, _COS])
    towards = np.stack([np.ones(len(nav)), np.clip(2.0 * bearing + rng.normal(0.0, 0.3, len(nav)), -1, 1)], axis=1)
    random = rng.uniform(-1.0, 1.0, (len(nav), 2))
    return np.where(seeking[:, None], towards, random).astype(np.float32)


class _Check:
    """Counts steps and broken invariants, samples memory."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.steps = self.episodes = 0
        self.failures: list[str] = []
        self.memory: list[tuple[int, float, float]] = []  # steps, RSS [MB], traced heap [MB]
        self.start = time.perf_counter()

    def fail(self, what: str) -> None:
        if len(self.failures) < 10:
            self.failures.append(f"step {self.steps}: {what}")

    def step(self, space: gym.Space, obs: Any, reward: float, terms: dict[str, float], length: int, limit: int
             ) -> None:
        self.steps += 1
        if not space.contains(obs):
            self.fail("observation outside its space")
        if not math.isfinite(reward):
            self.fail(f"reward {reward}")
        if terms and not math.isclose(sum(terms.values()), reward, rel_tol=1e-5, abs_tol=1e-5):
            self.fail(f"reward terms sum to {sum(terms.values())}, reward {reward}")
        if length > limit:
            self.fail(f"episode of {length} steps, limit {limit}")
        if self.steps % _SAMPLE == 0:
            heap = tracemalloc.get_traced_memory()[0] / 2**20 if tracemalloc.is_tracing() else math.nan
            self.memory.append((self.steps, _rss_mb(), heap))

    def row(self) -> str:
        rate = self.steps / (time.perf_counter() - self.start)
        if len(self.memory) >= 2:
            (s0, r0, h0), (s1, r1, h1) = self.memory[0], self.memory[-1]
            per = _SAMPLE / (s1 - s0)
            heap = f"{(h1 - h0) * per:+7.3f}" if math.isfinite(h1) else f"{'n/a':>7s}"
            growth = f"{(r1 - r0) * per:+7.2f} {heap}"
        else:
            growth = f"{'n/a':>7s} {'n/a':>7s}"
        rss = self.memory[-1][1] if self.memory else _rss_mb()
        return (f"{self.label:28s} {self.steps:8d} {self.episodes:6d} {rate:8.0f} {rss:8.1f} {growth}  "
                f"{'ok' if not self.failures else 'FAILED'}")


def soak_single(mode: str, steps: int, seed: int) -> _Check:
    check = _Check(f"single, {mode}")
    env = gym.make("SparusMSIS-v0", obs_mode=mode)
    limit = env.spec.max_episode_steps if env.spec and env.spec.max_episode_steps else sys.maxsize
    n_sectors = env.unwrapped.config.observation.sectors  # type: ignore[attr-defined]
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    seeking, length = np.array([False]), 0
    while check.steps < steps:
        obs, reward, terminated, truncated, info = env.step(_actions(obs, seeking, rng, n_sectors)[0])
        length += 1
        check.step(env.observation_space, obs, float(reward), reward_terms(info), length, limit)
        if terminated or truncated:
            check.episodes += 1
            seeking[:] = check.episodes % 2 == 1
            obs, _ = env.reset()
            length = 0
    env.close()
    return check


def soak_vector(mode: str, steps: int, num_envs: int, seed: int) -> _Check:
    check = _Check(f"vector N = {num_envs}, {mode}")
    envs = gym.make_vec("SparusMSIS-v0", num_envs=num_envs, obs_mode=mode)
    limit = sparus_gym.MAX_EPISODE_STEPS
    n_sectors = envs.unwrapped.config.observation.sectors  # type: ignore[attr-defined]
    rng = np.random.default_rng(seed)
    obs, _ = envs.reset(seed=seed)
    seeking = np.arange(num_envs) % 2 == 1
    length = np.zeros(num_envs, dtype=int)
    ended = np.zeros(num_envs, dtype=bool)
    space = envs.single_observation_space
    while check.steps < steps:
        obs, reward, terminated, truncated, info = envs.step(_actions(obs, seeking, rng, n_sectors))
        # NEXT_STEP autoreset: an env that ended last step was reset by this one and returns its first observation.
        length = np.where(ended, 0, length + 1)
        for i in range(num_envs):
            one = {k: v[i] for k, v in obs.items()} if isinstance(obs, dict) else obs[i]
            terms = {} if ended[i] else {k: float(v[i]) for k, v in reward_terms(info).items()}
            check.step(space, one, float(reward[i]), terms, int(length[i]), limit)
        ended = terminated | truncated
        check.episodes += int(ended.sum())
        seeking ^= ended
    envs.close()
    return check


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000, help="env steps per run (default 100000)")
    parser.add_argument("--num-envs", type=int, default=16, help="envs of the vector env (default 16)")
    parser.add_argument("--modes", nargs="+", default=list(OBS_MODES), choices=OBS_MODES)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--heap", action="store_true", help="also trace the Python heap (slow)")
    args = parser.parse_args()
    if args.heap:
        tracemalloc.start()
    print(f"sparus-gym {sparus_gym.__version__}\n$ {' '.join([os.path.basename(sys.executable), *sys.argv])}\n")
    print(f"{'run':28s} {'steps':>8s} {'resets':>6s} {'steps/s':>8s} {'RSS MB':>8s} {'MB/1e4 steps (RSS, heap)':>16s}")
    checks = []
    for mode in args.modes:
        for vector in (False, True):
            check = (soak_vector(mode, args.steps, args.num_envs, args.seed) if vector
                     else soak_single(mode, args.steps, args.seed))
            checks.append(check)
            print(check.row(), flush=True)
    failures = [(c.label, f) for c in checks for f in c.failures]
    for label, failure in failures:
        print(f"{label}: {failure}")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
