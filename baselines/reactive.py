"""A reactive heuristic on the ``sectors`` observation: steer for the free sector nearest the goal bearing.

The scripted demo policy of the env, in the spirit of Gymnasium's ``heuristic`` next to LunarLander:
a few lines of geometry, no map, no memory beyond what the observation carries.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from sparus_gym.baselines.base import ScriptedPolicy
from sparus_gym.baselines.simple import goal_bearing

from sparus_gym.config import EnvConfig
from sparus_gym.envs.observation import NAV_FIELDS

_YAW_RATE = NAV_FIELDS.index("yaw_rate")

__all__ = ["ReactivePolicy"]


class ReactivePolicy(ScriptedPolicy):
    """Head for the goal; when obstacles are remembered near the bearing, take the closest free sector.

    Args:
        env_config: The env it drives in: its sectors, and the sonar range and goal scale the
            observation is normalised by.
        safe_distance: A sector is free when its nearest detection is farther than this [m] and its
            two neighbours' are farther than half of it (sectors are only 15° wide).
        slow_distance: Full speed only while the way ahead is clear this far [m].
        gain: Yaw-rate command per radian of heading error.
        damping: Yaw-rate command removed per unit of the observed (normalised) yaw rate; the
            vehicle answers a yaw request in seconds, and without damping it overshoots into loops.
    """

    def __init__(
        self,
        env_config: EnvConfig | dict[str, Any] | None = None,
        safe_distance: float = 5.0,
        slow_distance: float = 15.0,
        gain: float = 1.0,
        damping: float = 0.5,
    ) -> None:
        super().__init__(env_config)
        self.n = n_sectors = self.platform.sectors
        self.range = self.platform.sonar_range
        self.safe = safe_distance
        self.slow = slow_distance
        self.gain = gain
        self.damping = damping
        width = 2 * math.pi / n_sectors
        self.centres = np.remainder(np.arange(n_sectors) * width + math.pi, 2 * math.pi) - math.pi

    def act(self, obs: np.ndarray, index: int) -> np.ndarray:
        ranges = obs[: self.n] * self.range
        goal = goal_bearing(obs[self.n :])
        goal_distance = float(obs[self.n]) * self.platform.goal_scale
        safe = min(self.safe, goal_distance)
        sides = np.minimum(np.roll(ranges, 1), np.roll(ranges, -1))
        clear = np.minimum(ranges, sides)
        free = (ranges > safe) & (sides > 0.5 * safe)
        error = np.abs(np.remainder(self.centres - goal + math.pi, 2 * math.pi) - math.pi)
        goal_sector = int(np.argmin(error))
        if free[goal_sector]:
            heading = goal
        elif free.any():
            heading = float(self.centres[np.flatnonzero(free)[np.argmin(error[free])]])
        else:  # boxed in: turn towards the most open side
            heading = float(self.centres[int(np.argmax(clear))])
        ahead = float(clear[0])
        surge = float(np.clip((ahead - 3.0) / self.slow, 0.2, 1.0)) * max(0.3, math.cos(heading))
        yaw_rate = float(obs[self.n + _YAW_RATE])
        return np.array([surge, np.clip(self.gain * heading - self.damping * yaw_rate, -1.0, 1.0)])
