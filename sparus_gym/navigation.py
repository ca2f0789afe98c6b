"""Dead-reckoning navigation: DVL ground velocity and AHRS heading integrated into a pose estimate."""

from __future__ import annotations

import math

import numpy as np

from .config import NavigationConfig

__all__ = ["DeadReckoning"]


class DeadReckoning:
    """Pose estimate that drifts like a DVL + AHRS navigator.

    Each episode draws a heading bias ``δψ`` and a DVL scale error ``s``, both ``N(0, drift/√2)``, so
    the expected position error after a distance ``d`` is ``d·sqrt(sin²δψ + s²) ≈ drift·d``; the DVL
    also adds white noise. With ``drift = 0`` and no noise the estimate equals the truth.

    Args:
        config: Drift parameters.
        pose: Initial true pose ``(x, y, yaw)``; navigation starts from a known fix.
        rng: Random generator (the env's ``np_random``).
    """

    def __init__(self, config: NavigationConfig, pose: tuple[float, float, float], rng: np.random.Generator) -> None:
        sigma = config.drift / math.sqrt(2.0)
        self.heading_bias = float(rng.normal(0.0, sigma)) if sigma > 0 else 0.0
        self.scale = 1.0 + (float(rng.normal(0.0, sigma)) if sigma > 0 else 0.0)
        self.noise = config.velocity_noise
        self.x, self.y = pose[0], pose[1]
        self.yaw = pose[2] + self.heading_bias
        self.u = self.v = self.r = 0.0  # measured body velocity over ground and yaw rate

    @property
    def pose(self) -> tuple[float, float, float]:
        """Estimated pose ``(x, y, yaw)``."""
        return self.x, self.y, self.yaw

    def update(
        self,
        dt: float,
        yaw_start: float,
        yaw_end: float,
        u_ground: float,
        v_ground: float,
        r: float,
        n_u: float,
        n_v: float,
    ) -> None:
        """Integrate one step of DVL and AHRS readings.

        Args:
            dt: Time step [s].
            yaw_start: True heading during the step, in whose frame the DVL velocity is given [rad].
            yaw_end: True heading at the end of the step [rad].
            u_ground: True surge velocity over ground in the ``yaw_start`` frame [m/s].
            v_ground: True sway velocity over ground [m/s].
            r: True yaw rate [rad/s].
            n_u: Standard-normal draw for the DVL surge noise (drawn in batches by the caller).
            n_v: Standard-normal draw for the DVL sway noise.
        """
        u_ground += self.noise * n_u
        v_ground += self.noise * n_v
        self.u, self.v, self.r = self.scale * u_ground, self.scale * v_ground, r
        heading = yaw_start + self.heading_bias
        c, s = math.cos(heading), math.sin(heading)
        self.x += (c * self.u - s * self.v) * dt
        self.y += (s * self.u + c * self.v) * dt
        self.yaw = yaw_end + self.heading_bias
