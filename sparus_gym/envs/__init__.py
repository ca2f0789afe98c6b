"""The env layer: the batched simulation core, the observation and action types, the single and
vector envs on it, rendering and interactive play.

It composes ``sim`` (what the world and the sensors do) with ``planning`` (what the route
observations and the residual action mode plan on) into what an agent sees and commands.
"""

from __future__ import annotations

from typing import Any

from sparus_gym.envs.sparus_msis import SparusMSISEnv
from sparus_gym.envs.vector import SparusMSISVectorEnv

__all__ = ["SparusMSISEnv", "SparusMSISVectorEnv", "warm_up"]


def warm_up(**env_kwargs: Any) -> None:
    """Compile, or load from the cache, every kernel an env made with ``env_kwargs`` runs.

    Call it in a parent process before starting workers: they then only read the cache instead of
    all compiling the same kernels at once.
    """
    env = SparusMSISEnv(**env_kwargs)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()
