"""Dead-reckoning navigation: DVL ground velocity and AHRS heading integrated into a pose estimate, with
the DVL's bottom-lock dropouts, and the current estimated from the DVL's sway over ground."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from sparus_gym.config import NavigationConfig
from sparus_gym.jit import plain

__all__ = ["CurrentEstimator", "DeadReckoning", "NavState"]


class NavState(NamedTuple):
    """The navigators of ``n`` vehicles as the kernels read and write them: the DVL's noise, then one row
    per vehicle."""

    noise: float  # standard deviation of the DVL's white noise [m/s]
    heading_bias: np.ndarray  # the AHRS's heading error this episode [rad]
    scale: np.ndarray  # the DVL's scale factor this episode
    x: np.ndarray  # estimated pose [m]
    y: np.ndarray  # [m]
    yaw: np.ndarray  # [rad]
    u: np.ndarray  # measured body velocity over ground [m/s]
    v: np.ndarray  # [m/s]
    r: np.ndarray  # measured yaw rate [rad/s]
    lock: np.ndarray  # bool: the DVL has bottom lock
    lose: float  # probability that a locked DVL loses lock by its next reading
    regain: float  # probability that an unlocked one regains it


class DeadReckoning:
    """Pose estimates of ``n`` vehicles that drift like a DVL + AHRS navigator.

    Each episode draws a heading bias ``δψ`` and a DVL scale error ``s``, both ``N(0, drift/√2)``, so
    the expected position error after a distance ``d`` is ``d·sqrt(sin²δψ + s²) ≈ drift·d``; the DVL
    also adds white noise. With ``drift = 0`` and no noise the estimate equals the truth.

    The DVL loses bottom lock (soft mud, weed, steep slopes, bubbles, fish, out of range) as a two-state
    Markov process in continuous time: lock is lost at rate ``a = f / ((1 - f) L)`` and regained at
    ``b = 1 / L``, so that a dropout lasts ``L = dropout_length`` on average and the long-run fraction of
    time without lock is ``f = dropout_fraction``. Sampled at each reading ``period`` apart, lock is lost
    with probability ``f (1 - exp(-(a + b) period))`` and regained with ``(1 - f) (1 - exp(-(a + b) period))``,
    the exact transition of the continuous process, whose stationary fraction is ``f`` exactly. Without
    lock the navigator has no velocity over ground: it dead-reckons on its last reading, held in the body
    frame and turned with the AHRS heading, and reports that reading as its velocity.

    Args:
        config: Drift and dropout parameters.
        n: Number of vehicles.
        period: Time between the DVL's readings (the physics period) [s].
    """

    def __init__(self, config: NavigationConfig, n: int = 1, period: float = 0.1) -> None:
        self.sigma = config.drift / math.sqrt(2.0)
        self.noise = config.velocity_noise
        f = config.dropout_fraction
        settle = -math.expm1(-period / ((1.0 - f) * config.dropout_length))  # 1 - exp(-(a + b) period)
        self.lose, self.regain = f * settle, (1.0 - f) * settle
        self.heading_bias = np.zeros(n)
        self.scale = np.ones(n)
        #: Estimated pose x, y [m], yaw [rad] of each vehicle; ``x``, ``y``, ``yaw`` are its columns.
        self.estimate = np.zeros((n, 3))
        #: Measured body velocity over ground u, v [m/s] and yaw rate r [rad/s]; columns ``u``, ``v``, ``r``.
        self.velocity = np.zeros((n, 3))
        # Column views, so the kernels update single values and observers read whole rows for free.
        self.x, self.y, self.yaw = self.estimate.T
        self.u, self.v, self.r = self.velocity.T
        #: Whether each vehicle's DVL has bottom lock.
        self.lock = np.ones(n, dtype=np.bool_)
        #: The arrays above as the kernels take them.
        self.state = NavState(self.noise, self.heading_bias, self.scale, self.x, self.y, self.yaw, self.u, self.v,
                              self.r, self.lock, self.lose, self.regain)

    def reset(self, row: int, pose: tuple[float, float, float], rng: np.random.Generator, lock: bool = True) -> None:
        """Start vehicle ``row`` from a known fix ``pose`` (its true pose), with new drift errors, its DVL
        with bottom ``lock`` or without."""
        self.heading_bias[row] = rng.normal(0.0, self.sigma) if self.sigma > 0 else 0.0
        self.scale[row] = 1.0 + (rng.normal(0.0, self.sigma) if self.sigma > 0 else 0.0)
        self.x[row], self.y[row] = pose[0], pose[1]
        self.yaw[row] = pose[2] + self.heading_bias[row]
        self.u[row] = self.v[row] = self.r[row] = 0.0
        self.lock[row] = lock

    def step_locks(self, draws: np.ndarray, active: np.ndarray | None = None) -> None:
        """Advance the bottom lock of the ``active`` vehicles (all if None) by one reading, with uniforms
        ``draws`` in [0, 1) (drawn by the caller, per vehicle); call before :meth:`update`."""
        if active is None:
            active = np.ones(len(self.x), dtype=np.bool_)
        _step_locks(draws, active, plain(self.state))

    def pose(self, row: int) -> tuple[float, float, float]:
        """Estimated pose ``(x, y, yaw)`` of vehicle ``row``."""
        return float(self.x[row]), float(self.y[row]), float(self.yaw[row])

    def update(
        self,
        dt: float,
        yaw_start: np.ndarray,
        yaw_end: np.ndarray,
        vx: np.ndarray,
        vy: np.ndarray,
        r: np.ndarray,
        n_u: np.ndarray,
        n_v: np.ndarray,
        active: np.ndarray | None = None,
    ) -> None:
        """Integrate one step of DVL and AHRS readings of the ``active`` vehicles.

        Args:
            dt: Time step [s].
            yaw_start: True heading during the step, in whose frame the DVL measures [rad].
            yaw_end: True heading at the end of the step [rad].
            vx: True world-frame velocity over ground, x [m/s].
            vy: True world-frame velocity over ground, y [m/s].
            r: True yaw rate [rad/s].
            n_u: Standard-normal draws for the DVL surge noise (drawn by the caller, per env).
            n_v: Standard-normal draws for the DVL sway noise.
            active: Which vehicles moved (all if None).
        """
        if active is None:
            active = np.ones(len(self.x), dtype=np.bool_)
        _update(dt, yaw_start, yaw_end, vx, vy, r, n_u, n_v, active, plain(self.state))


@njit(cache=True)
def _update(dt, yaw_start, yaw_end, vx, vy, r, n_u, n_v, active, nav):  # pragma: no cover - compiled
    nav = NavState(*nav)
    for i in range(nav.x.shape[0]):
        if active[i]:
            update_one(i, dt, yaw_start[i], yaw_end[i], vx[i], vy[i], r[i], n_u[i], n_v[i], nav)


@njit(cache=True)
def update_one(i, dt, yaw_start, yaw_end, vx, vy, r, n_u, n_v, nav):  # pragma: no cover - compiled
    """Integrate vehicle ``i``'s DVL and AHRS readings of one step into ``nav`` (:class:`NavState`; see
    :meth:`DeadReckoning.update`); without bottom lock its last DVL reading stands in."""
    bias, scale, x, y, yaw, u, v, r_meas = nav.heading_bias, nav.scale, nav.x, nav.y, nav.yaw, nav.u, nav.v, nav.r
    noise = nav.noise
    if nav.lock[i]:
        # The DVL sees the velocity over ground in the body frame of the step.
        c, s = math.cos(yaw_start), math.sin(yaw_start)
        u_ground = c * vx + s * vy + noise * n_u
        v_ground = c * vy - s * vx + noise * n_v
        u[i], v[i] = scale[i] * u_ground, scale[i] * v_ground
    r_meas[i] = r
    heading = yaw_start + bias[i]
    c, s = math.cos(heading), math.sin(heading)
    x[i] += (c * u[i] - s * v[i]) * dt
    y[i] += (s * u[i] + c * v[i]) * dt
    yaw[i] = yaw_end + bias[i]


@njit(cache=True)
def _step_locks(draws, active, nav):  # pragma: no cover - compiled
    nav = NavState(*nav)
    for i in range(nav.x.shape[0]):
        if active[i]:
            lock_one(i, draws[i], nav)


@njit(cache=True)
def lock_one(i, draw, nav):  # pragma: no cover - compiled
    """Vehicle ``i``'s bottom lock after one more reading, by the uniform ``draw`` (see :class:`DeadReckoning`)."""
    if nav.lock[i]:
        nav.lock[i] = not draw < nav.lose
    else:
        nav.lock[i] = draw < nav.regain


class CurrentEstimator:
    """The water current of ``n`` vehicles, estimated from what their DVLs read across the heading.

    Across its heading nothing holds a vehicle, so its sway over ground is the current's component
    across the heading ``n(ψ) = (-sin ψ, cos ψ)``, up to the sideslip of turning: readings while the yaw
    rate is ``turn_rate`` or more are left out. One heading observes one component; the headings held
    over time give the vector, by least squares ``A c = b`` with ``A = Σ n nᵀ`` and ``b = Σ v n``, each
    reading weighted ``exp(-age / time_constant)``. A small ridge keeps an unobserved component at zero.

    Args:
        n: Number of vehicles.
        period: Time between readings [s].
        time_constant: Readings this old weigh ``1/e`` [s].
        turn_rate: Readings at this yaw rate or more are left out [rad/s].
    """

    def __init__(self, n: int, period: float, time_constant: float, turn_rate: float) -> None:
        self.forget = math.exp(-period / time_constant)
        self.turn_rate = turn_rate
        self._a = np.zeros((n, 2, 2))
        self._b = np.zeros((n, 2))
        #: Estimated world-frame current x, y of each vehicle [m/s].
        self.current = np.zeros((n, 2))

    def reset(self, row: int) -> None:
        """Forget vehicle ``row``'s readings (a new episode)."""
        self._a[row] = 0.0
        self._b[row] = 0.0
        self.current[row] = 0.0

    def update(self, yaw: np.ndarray, sway: np.ndarray, yaw_rate: np.ndarray, live: np.ndarray | None = None) -> None:
        """Add one reading per ``live`` vehicle (all if None): heading ``yaw`` [rad], DVL sway over ground
        [m/s], yaw rate [rad/s]. The others keep their estimate."""
        forget = np.full(len(self._b), self.forget) if live is None else np.where(live, self.forget, 1.0)
        self._a *= forget[:, None, None]
        self._b *= forget[:, None]
        n = np.stack([-np.sin(yaw), np.cos(yaw)], axis=-1)
        steady = np.abs(yaw_rate) < self.turn_rate
        steady = (steady if live is None else steady & live)[:, None]
        self._a += np.where(steady[:, :, None], n[:, :, None] * n[:, None, :], 0.0)
        self._b += np.where(steady, sway[:, None] * n, 0.0)
        self.current[:] = np.linalg.solve(self._a + 1e-3 * np.eye(2), self._b[:, :, None])[:, :, 0]
