"""The smallest training config that exercises the whole path: 2 batched envs on rock fields, 256 steps."""

from __future__ import annotations

from typing import Any


def tiny_training(**change: Any) -> dict[str, Any]:
    """The tiny batched PPO config, with top-level keys of ``change`` replaced."""
    return {
        "algo": "ppo",
        "n_envs": 2,
        "vec_env": "batched",
        "total_timesteps": 256,
        "policy": "MlpPolicy",
        "normalize": True,
        "hyperparams": {"n_steps": 64, "batch_size": 64, "n_epochs": 1, "policy_kwargs": {"net_arch": [16]}},
        "eval": {"suites": ["rocks-val"], "episodes": 1, "freq": 128},
        "checkpoint_freq": 128,
        "env_kwargs": {"map": "rocks"},
        **change,
    }
