"""The lower bounds of the benchmark, which any policy should clear: head straight for the goal, or act at random."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from sparus_gym.baselines.base import ScriptedPolicy

from sparus_gym.config import EnvConfig
from sparus_gym.envs.observation import NAV_FIELDS

__all__ = ["RandomPolicy", "StraightPolicy", "goal_bearing"]

_GOAL_SIN = NAV_FIELDS.index("goal_sin")
_GOAL_COS = NAV_FIELDS.index("goal_cos")


def goal_bearing(nav: np.ndarray) -> float:
    """Goal bearing relative to the estimated heading [rad], from the navigation vector."""
    return math.atan2(float(nav[_GOAL_SIN]), float(nav[_GOAL_COS]))


class StraightPolicy(ScriptedPolicy):
    """Full speed towards the goal, turning at a rate proportional to the bearing error; blind."""

    def __init__(self, env_config: EnvConfig | dict[str, Any] | None = None, gain: float = 2.0) -> None:
        super().__init__(env_config)
        self.n_sectors = self.platform.sectors
        self.gain = gain

    def act(self, obs: np.ndarray, index: int) -> np.ndarray:
        bearing = goal_bearing(obs[self.n_sectors :])
        return np.array([1.0, np.clip(self.gain * bearing, -1.0, 1.0)])


class RandomPolicy(ScriptedPolicy):
    """Uniform random actions from its own seeded generator."""

    def __init__(self, env_config: EnvConfig | dict[str, Any] | None = None, seed: int = 0) -> None:
        super().__init__(env_config)
        self.rng = np.random.default_rng(seed)

    def act(self, obs: np.ndarray, index: int) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, 2)
