"""Ocean current: a uniform mean plus a slow first-order Gauss–Markov variation of speed and direction."""

from __future__ import annotations

import math

import numpy as np

from .config import CurrentConfig

__all__ = ["OceanCurrent"]


class OceanCurrent:
    """Horizontal current over each map of a batch of ``n`` envs, as UUV Simulator models it.

    Speed and direction each follow ``x' = -(x - mean) / tau + noise``, discretised exactly so that
    the stationary standard deviation is ``speed_sigma`` and ``direction_sigma`` whatever the step.

    Args:
        config: Variation parameters.
        n: Number of envs.
    """

    def __init__(self, config: CurrentConfig, n: int = 1) -> None:
        self.tau = config.time_constant
        self.sigma = (config.speed_sigma, math.radians(config.direction_sigma))
        self.mean_speed = np.zeros(n)  # [m/s]
        self.mean_direction = np.zeros(n)  # direction the water flows to [rad]
        self.speed_dev = np.zeros(n)
        self.direction_dev = np.zeros(n)

    def reset(self, row: int, speed: float, direction: float, rng: np.random.Generator) -> None:
        """Env ``row``'s current: mean ``speed`` [m/s] towards ``direction`` [rad]; ``rng`` draws the
        initial deviation from the stationary distribution, so the statistics do not depend on the
        episode age."""
        self.mean_speed[row] = speed
        self.mean_direction[row] = direction
        self.speed_dev[row] = rng.normal(0.0, self.sigma[0])
        self.direction_dev[row] = rng.normal(0.0, self.sigma[1])

    @property
    def speed(self) -> np.ndarray:
        """Current speed now, never negative [m/s]."""
        return np.maximum(self.mean_speed + self.speed_dev, 0.0)

    @property
    def direction(self) -> np.ndarray:
        """Direction the water flows to now [rad]."""
        return self.mean_direction + self.direction_dev

    @property
    def velocity(self) -> tuple[np.ndarray, np.ndarray]:
        """World-frame current velocity [m/s]."""
        s, d = self.speed, self.direction
        return s * np.cos(d), s * np.sin(d)

    def advance(self, dt: float, n_speed: np.ndarray, n_direction: np.ndarray, rows: np.ndarray | None = None) -> None:
        """Step the Gauss–Markov processes of envs ``rows`` (a mask; all if None) by ``dt`` seconds with
        standard-normal innovations."""
        phi = math.exp(-dt / self.tau)
        scale = math.sqrt(1.0 - phi * phi)
        speed = phi * self.speed_dev + scale * self.sigma[0] * n_speed
        direction = phi * self.direction_dev + scale * self.sigma[1] * n_direction
        self.speed_dev = speed if rows is None else np.where(rows, speed, self.speed_dev)
        self.direction_dev = direction if rows is None else np.where(rows, direction, self.direction_dev)
