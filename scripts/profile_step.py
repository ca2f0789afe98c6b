"""Profile SparusMSIS-v0 steps with pyinstrument (``pip install pyinstrument``): where a step's time goes.

    python scripts/profile_step.py --num-envs 0 > docs/profiles/step-after-single.txt
    python scripts/profile_step.py --num-envs 64 > docs/profiles/step-after-vector64.txt

``--num-envs 0`` profiles the single env (``gym.make``), N > 0 the native vector env with N envs; both
with uniform random actions and resets included, after a warm-up that compiles or loads the kernels.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
from pyinstrument import Profiler

import sparus_gym  # noqa: F401  (registers the env)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-envs", type=int, default=0, help="0: the single env; N: the vector env (default 0)")
    parser.add_argument("--seconds", type=float, default=10.0, help="profiled time (default 10)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    env: gym.Env | gym.vector.VectorEnv
    if args.num_envs:
        env = gym.make_vec("SparusMSIS-v0", num_envs=args.num_envs)
    else:
        env = gym.make("SparusMSIS-v0")
    env.reset(seed=args.seed)
    env.action_space.seed(args.seed)

    def step() -> None:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if not args.num_envs and (terminated or truncated):
            env.reset()

    for _ in range(100):  # compile or load the kernels outside the profile
        step()
    profiler = Profiler(interval=0.0005)
    steps = 0
    profiler.start()
    start = time.perf_counter()
    while time.perf_counter() - start < args.seconds:
        step()
        steps += 1
    profiler.stop()
    rate = steps * max(args.num_envs, 1) / (time.perf_counter() - start)
    what = f"vector env, N = {args.num_envs}" if args.num_envs else "single env"
    print(f"{what}: {rate:.0f} env steps/s under the profiler (np {np.__version__})")
    print(profiler.output_text(unicode=True, color=False))


if __name__ == "__main__":
    main()
