"""Train RLlib's PPO on SparusMSIS-v0 for a few iterations: the env registered for RLlib's workers.

    python scripts/rllib_ppo.py --iterations 3 --map rocks

Needs ``ray[rllib]``, which pins its own Gymnasium (``gymnasium==1.2.2`` for Ray 2.61): install it in
a virtualenv of its own, beside this package (``pip install -e . "ray[rllib]"``), not into the one of
``pip install ".[train]"`` (see the README's Ray section). The project's own trainer is
stable-baselines3; this shows the env working under RLlib, it is not a second training path.
"""

from __future__ import annotations

import argparse
from typing import Any

import gymnasium as gym


def make_env(context: Any) -> gym.Env:
    """The env for an RLlib env runner: ``context`` (an ``EnvContext``, a dict of ``gym.make``
    keywords) configures it, and the ``sparus_gym:`` prefix makes the worker import the package."""
    return gym.make("sparus_gym:SparusMSIS-v0", **dict(context))


def train(iterations: int, env_config: dict[str, Any], seed: int = 0) -> list[dict[str, Any]]:
    """``iterations`` PPO iterations on a local Ray; each iteration's mean episode return and steps."""
    import ray
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.tune.registry import register_env

    ray.init(ignore_reinit_error=True, include_dashboard=False, log_to_driver=False)
    register_env("SparusMSIS-v0", make_env)
    config = (
        PPOConfig()
        .environment("SparusMSIS-v0", env_config=env_config)
        .env_runners(num_env_runners=1, num_envs_per_env_runner=1, rollout_fragment_length=200)
        .training(train_batch_size_per_learner=400, minibatch_size=100, num_epochs=2)
        .debugging(seed=seed)
    )
    algo = config.build_algo()
    history = []
    try:
        for _ in range(iterations):
            result = algo.train()
            runners = result.get("env_runners", {})
            history.append({"iteration": result["training_iteration"],
                            "env_steps": runners.get("num_env_steps_sampled_lifetime"),
                            "episode_return_mean": runners.get("episode_return_mean")})
    finally:
        algo.stop()
    return history


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--map", default="rocks", help="map family or map (the env's map= keyword)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for row in train(args.iterations, {"map": args.map}, args.seed):
        print(row)


if __name__ == "__main__":
    main()
