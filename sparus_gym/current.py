"""Ocean current: a uniform mean plus a slow first-order Gauss–Markov variation of speed and direction."""

from __future__ import annotations

import math

import numpy as np

from .config import CurrentConfig

__all__ = ["OceanCurrent"]


class OceanCurrent:
    """Horizontal current over the whole map, as UUV Simulator models it.

    Speed and direction each follow ``x' = -(x - mean) / tau + noise``, discretised exactly so that
    the stationary standard deviation is ``speed_sigma`` and ``direction_sigma`` whatever the step.

    Args:
        config: Variation parameters.
        speed: Mean speed [m/s].
        direction: Mean direction the water flows to [rad].
        rng: Random generator (the env's ``np_random``) for the initial deviation; the caller draws
            the innovations of :meth:`advance` in batches, which is cheaper than one draw a step.
    """

    def __init__(self, config: CurrentConfig, speed: float, direction: float, rng: np.random.Generator) -> None:
        self.mean_speed = speed
        self.mean_direction = direction
        self.tau = config.time_constant
        self.sigma = (config.speed_sigma, math.radians(config.direction_sigma))
        # Start from the stationary distribution so the statistics do not depend on the episode age.
        self.speed_dev = float(rng.normal(0.0, self.sigma[0]))
        self.direction_dev = float(rng.normal(0.0, self.sigma[1]))

    @property
    def speed(self) -> float:
        """Current speed now, never negative [m/s]."""
        return max(self.mean_speed + self.speed_dev, 0.0)

    @property
    def direction(self) -> float:
        """Direction the water flows to now [rad]."""
        return self.mean_direction + self.direction_dev

    @property
    def velocity(self) -> tuple[float, float]:
        """World-frame current velocity [m/s]."""
        s, d = self.speed, self.direction
        return s * math.cos(d), s * math.sin(d)

    def advance(self, dt: float, n_speed: float, n_direction: float) -> None:
        """Step the Gauss–Markov processes by ``dt`` seconds with standard-normal innovations."""
        phi = math.exp(-dt / self.tau)
        scale = math.sqrt(1.0 - phi * phi)
        self.speed_dev = phi * self.speed_dev + scale * self.sigma[0] * n_speed
        self.direction_dev = phi * self.direction_dev + scale * self.sigma[1] * n_direction
