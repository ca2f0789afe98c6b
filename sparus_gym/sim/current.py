"""Ocean current: a uniform mean plus a slow first-order Gauss–Markov variation of speed and direction,
the mean direction turning at a steady rate (veer)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from sparus_gym.config import CurrentConfig
from sparus_gym.jit import plain

__all__ = ["CurrentState", "OceanCurrent"]


class CurrentState(NamedTuple):
    """The current of ``n`` envs as its kernels read and write it: one row per env."""

    mean_speed: np.ndarray  # [m/s]
    mean_direction: np.ndarray  # direction the water flows to [rad]
    speed_dev: np.ndarray  # Gauss–Markov deviation of the speed [m/s]
    direction_dev: np.ndarray  # and of the direction [rad]
    veer: np.ndarray  # turn rate of the mean direction, counter-clockwise positive [rad/s]


class OceanCurrent:
    """Horizontal current over each map of a batch of ``n`` envs, as UUV Simulator models it.

    Speed and direction each follow ``x' = -(x - mean) / tau + noise``, discretised exactly so that
    the stationary standard deviation is ``speed_sigma`` and ``direction_sigma`` whatever the step.
    The mean direction veers: it turns by ``±veer_rate`` each minute, the sign drawn per episode, as a
    tidal stream turns or a vehicle crosses an eddy's shear; ``t`` seconds into an episode it is the
    starting direction ``± veer_rate · t``.

    Args:
        config: Variation parameters.
        n: Number of envs.
    """

    def __init__(self, config: CurrentConfig, n: int = 1) -> None:
        self.tau = config.time_constant
        self.sigma = (config.speed_sigma, math.radians(config.direction_sigma))
        self.veer_rate = math.radians(config.veer_rate) / 60.0  # [rad/s]
        #: The arrays of :class:`CurrentState`, also each under its own name.
        self.state = CurrentState(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n))
        self.mean_speed, self.mean_direction, self.speed_dev, self.direction_dev, self.veer = self.state

    def reset(self, row: int, speed: float, direction: float, rng: np.random.Generator,
              clockwise: bool = False) -> None:
        """Env ``row``'s current: mean ``speed`` [m/s] towards ``direction`` [rad], veering ``clockwise``
        or not; ``rng`` draws the initial deviation from the stationary distribution, so the statistics
        do not depend on the episode age."""
        self.mean_speed[row] = speed
        self.mean_direction[row] = direction
        self.speed_dev[row] = rng.normal(0.0, self.sigma[0])
        self.direction_dev[row] = rng.normal(0.0, self.sigma[1])
        self.veer[row] = -self.veer_rate if clockwise else self.veer_rate

    @property
    def speed(self) -> np.ndarray:
        """Current speed now, never negative [m/s]."""
        return np.maximum(self.mean_speed + self.speed_dev, 0.0)

    @property
    def direction(self) -> np.ndarray:
        """Direction the water flows to now [rad]."""
        return self.mean_direction + self.direction_dev

    def advance(
        self, dt: float, n_speed: np.ndarray, n_direction: np.ndarray, rows: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Step the Gauss–Markov processes of envs ``rows`` (a mask; all if None) by ``dt`` seconds with
        standard-normal innovations.

        Returns:
            The world-frame current velocity of every env afterwards [m/s].
        """
        rows = np.ones(len(self.speed_dev), dtype=np.bool_) if rows is None else rows
        vx, vy = np.empty(len(rows)), np.empty(len(rows))
        _advance(self.gains(dt), n_speed, n_direction, rows, plain(self.state), vx, vy)
        return vx, vy

    def gains(self, dt: float) -> tuple[float, float, float, float]:
        """The exact discretisation over ``dt`` seconds: the decay of a deviation, the standard
        deviations of the speed [m/s] and direction [rad] innovations, and ``dt`` (for the veer)."""
        phi = math.exp(-dt / self.tau)
        scale = math.sqrt(1.0 - phi * phi)
        return phi, scale * self.sigma[0], scale * self.sigma[1], dt


@njit(cache=True)
def _advance(gains, n_speed, n_direction, rows, s, vx, vy):  # pragma: no cover - compiled
    s = CurrentState(*s)
    for i in range(rows.shape[0]):
        if rows[i]:
            vx[i], vy[i] = advance_one(i, gains, n_speed[i], n_direction[i], s)
        else:
            vx[i], vy[i] = velocity(s.mean_speed[i] + s.speed_dev[i], s.mean_direction[i] + s.direction_dev[i])


@njit(cache=True)
def advance_one(i, gains, n_speed, n_direction, s):  # pragma: no cover - compiled
    """Step env ``i``'s processes (``s``: :class:`CurrentState`) with ``gains`` (:meth:`OceanCurrent.gains`);
    returns its velocity."""
    phi, sigma_speed, sigma_direction, dt = gains
    if s.veer[i] != 0.0:
        s.mean_direction[i] += s.veer[i] * dt
    s.speed_dev[i] = phi * s.speed_dev[i] + sigma_speed * n_speed
    s.direction_dev[i] = phi * s.direction_dev[i] + sigma_direction * n_direction
    return velocity(s.mean_speed[i] + s.speed_dev[i], s.mean_direction[i] + s.direction_dev[i])


@njit(cache=True)
def velocity(speed, direction):  # pragma: no cover - compiled
    """World-frame velocity of a current of ``speed`` (clipped at 0) towards ``direction``."""
    speed = max(speed, 0.0)
    return speed * math.cos(direction), speed * math.sin(direction)
