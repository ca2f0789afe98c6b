"""What a planner knows of the env it drives in, read from the env's config."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from sparus_gym.config import EnvConfig, make_config

__all__ = ["Platform"]


@dataclass(frozen=True)
class Platform:
    """What a scripted policy knows of the env it drives in, all read from the env's config: the
    sonar's geometry, the vehicle's hull and set-point limits, the agent period and the scales the
    observation is normalised by. A policy holds none of these of its own, so it cannot disagree with
    the env (a planner with a 50 m sonar in a 30 m env marks every beam that saw nothing as a hit)."""

    sonar_range: float  # [m]
    beam_width: float  # the sonar's horizontal beam width [rad]
    max_surge: float  # surge set-point of action +1 [m/s]
    max_reverse: float  # astern set-point of action -1 [m/s]
    max_yaw_rate: float  # yaw-rate set-point of action ±1 [rad/s]
    hull_radius: float  # [m]
    hull_half_length: float  # half the distance between the hull's end-cap centres [m]
    control_period: float  # time between decisions [s]
    sectors: int  # bearing sectors of the ``sectors`` observation
    goal_scale: float  # the observation's goal distance is divided by this [m]

    @classmethod
    def of(cls, config: EnvConfig | dict[str, Any] | None = None) -> Platform:
        """The platform of the env ``config`` (an :class:`EnvConfig` or its overrides; None: the defaults)."""
        c = config if isinstance(config, EnvConfig) else make_config(config)
        v = c.vehicle
        return cls(
            sonar_range=c.sonar.range,
            beam_width=math.radians(c.sonar.beam_width),
            max_surge=v.max_surge,
            max_reverse=v.max_reverse,
            max_yaw_rate=v.max_yaw_rate,
            hull_radius=v.hull_radius,
            hull_half_length=(v.length - v.diameter) / 2,
            control_period=c.control_period,
            sectors=c.observation.sectors,
            goal_scale=c.observation.goal_scale,
        )
