"""Artificial potential fields (Khatib 1986; the virtual force field of Koren & Borenstein 1991).

The goal attracts with a constant-magnitude force, each remembered detection within the influence
distance ``d0`` repels with ``k_rep (1/d - 1/d0) / d²``; the vehicle steers along the resultant and
slows when it points away from the heading. Its classic failure modes stay visible on purpose: local
minima in front of obstacles symmetric about the goal line, no way between closely spaced columns
when their repulsion closes the gap, and oscillation in narrow passages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from sparus_gym.baselines.base import ScriptedPolicy
from sparus_gym.baselines.simple import goal_bearing

from sparus_gym.checks import check_parameters
from sparus_gym.config import EnvConfig
from sparus_gym.envs.observation import NAV_FIELDS

__all__ = ["APFParams", "APFPolicy"]

_YAW_RATE = NAV_FIELDS.index("yaw_rate")


@dataclass(frozen=True)
class APFParams:
    """Potential-field parameters; values in ``configs/baselines/apf.yaml``."""

    #: Sane ranges: zeros that divide, and values that would size a grid beyond memory, are refused.
    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "k_att": (0.001, 100.0),
        "k_rep": (0.0, 10000.0),
        "influence": (0.001, 100.0),
        "min_distance": (0.001, 10.0),
        "cell": (0.05, 10.0),
        "heading_gain": (0.0, 100.0),
        "damping": (0.0, 10.0),
        "max_surge": (0.0, 1.0),
    }

    k_att: float  # attractive force towards the goal (constant magnitude)
    k_rep: float  # repulsive gain [m²]
    influence: float  # d0: detections farther than this do not repel [m]
    min_distance: float  # repulsion is evaluated no closer than this, to keep it finite [m]
    cell: float  # detections are merged into cells of this size before repelling [m]
    heading_gain: float  # yaw-rate command per radian between the heading and the force
    damping: float  # yaw-rate command removed per unit of normalised measured yaw rate
    max_surge: float  # surge command when the force points straight ahead (fraction of full)


class APFPolicy(ScriptedPolicy):
    """Steer along the sum of goal attraction and obstacle repulsion (``dict`` observations)."""

    obs_mode = "dict"

    def __init__(self, env_config: EnvConfig | dict[str, Any] | None = None, **params: Any) -> None:
        super().__init__(env_config)
        self.params = check_parameters(APFParams, "apf", params)

    def force(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Resultant force in the body frame (x forward, y to port)."""
        p = self.params
        bearing = goal_bearing(obs["nav"])
        total = p.k_att * np.array([math.cos(bearing), math.sin(bearing)])
        n = int(obs["detections_count"][0])
        if n:
            rel = obs["detections"][:n, :2].astype(float)
            # One repelling point per occupied cell, as in the VFF's certainty grid: repeated pings
            # of one obstacle must not multiply its repulsion.
            cells = np.unique(np.floor(rel / p.cell).astype(np.int64), axis=0)
            rel = (cells + 0.5) * p.cell
            d = np.maximum(np.hypot(rel[:, 0], rel[:, 1]), p.min_distance)
            near = d < p.influence
            if near.any():
                magnitude = p.k_rep * (1.0 / d[near] - 1.0 / p.influence) / d[near] ** 2
                total -= (magnitude[:, None] * rel[near] / d[near, None]).sum(axis=0)
        return total

    def act(self, obs: dict[str, np.ndarray], index: int) -> np.ndarray:
        p = self.params
        fx, fy = self.force(obs)
        error = math.atan2(fy, fx)
        yaw = p.heading_gain * error - p.damping * float(obs["nav"][_YAW_RATE])
        surge = p.max_surge * max(0.0, math.cos(error))
        return np.clip(np.array([surge, yaw]), -1.0, 1.0)
