"""Sparus II AUV: 3-DOF dynamics (surge, sway, yaw), thrusters and the COLA2-style velocity controller.

Relative to the water, with ``ν = (u, v, r)`` in the body frame (x forward, y to port, z up):

    m_u u̇ = τ_u + m_v v r − (X_u + X_uu|u|) u
    m_v v̇ =     − m_u u r − (Y_v + Y_vv|v|) v + Y_t
    I_r ṙ = τ_r − (m_v − m_u) u v − (N_r + N_rr|r|) r + x_t Y_t

The masses include added mass, so the destabilising Munk moment ``(m_v − m_u) u v`` appears. The two
thruster housings at ``x_t`` (aft) carry their own cross-flow drag ``Y_t = −2 Y_tvv |v_t| v_t`` at
``v_t = v + x_t r``; placed there rather than lumped at the centre, they act as the tail fins that keep
the vehicle directionally stable. Sway has no actuator, so a cross current drifts the vehicle.

Two horizontal thrusters at ``±arm`` give ``τ_u = T_l + T_r`` and ``τ_r = arm (T_r − T_l)``; they
saturate (reverse thrust is weaker; see :func:`_allocate` for how a request that does not fit is cut)
and follow their commands with a first-order lag. The controller turns surge-speed and yaw-rate
set-points into thruster commands with feed-forward from the damping model plus PI feedback on the
DVL and gyro readings.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from sparus_gym.config import VehicleConfig
from sparus_gym.jit import plain

__all__ = ["SparusII", "VehicleParams", "VehicleState"]


class VehicleParams(NamedTuple):
    """The model's constants in the form the kernel reads them (see :class:`VehicleConfig`)."""

    mass_surge: float
    mass_sway: float
    inertia_yaw: float
    x_u: float
    y_v: float
    n_r: float
    x_uu: float
    y_vv: float
    n_rr: float
    thruster_x: float
    thruster_sway_drag: float
    thrust_forward: float
    thrust_reverse: float
    arm: float
    time_constant: float
    surge_kp: float
    surge_ki: float
    yaw_kp: float
    yaw_ki: float
    max_surge: float  # the set-points of a full action: forward and reverse surge [m/s], yaw rate [rad/s]
    max_reverse: float
    max_yaw_rate: float


class VehicleState(NamedTuple):
    """The state of ``n`` vehicles as the kernels read and write it: one row per vehicle."""

    u: np.ndarray  # velocity relative to the water, body frame [m/s]
    v: np.ndarray  # [m/s]
    r: np.ndarray  # [rad/s]
    thrust: np.ndarray  # (n, 2) actual thrust of the left and right thrusters [N]
    integral: np.ndarray  # (n, 2) PI integrators of the surge and yaw loops


class SparusII:
    """State and dynamics of ``n`` vehicles, integrated with semi-implicit Euler at the physics rate.

    Args:
        config: Vehicle parameters.
        n: Number of vehicles (one per env of a batch).
    """

    def __init__(self, config: VehicleConfig, n: int = 1) -> None:
        self.config = config
        c = config
        self.params = VehicleParams(  # type: ignore[call-arg]
            c.mass_surge, c.mass_sway, c.inertia_yaw, *map(float, c.damping_linear), *map(float, c.damping_quadratic),
            c.thruster_x, c.thruster_sway_drag, c.thrust_forward, c.thrust_reverse, c.thruster_arm,
            c.thruster_time_constant, *map(float, c.surge_gains), *map(float, c.yaw_gains),
            c.max_surge, c.max_reverse, c.max_yaw_rate,
        )
        #: What the set-points of a full action are: forward and reverse surge [m/s], yaw rate [rad/s].
        self.limits = (c.max_surge, c.max_reverse, c.max_yaw_rate)
        #: The arrays of :class:`VehicleState`, also each under its own name.
        self.state = VehicleState(np.zeros(n), np.zeros(n), np.zeros(n), np.zeros((n, 2)), np.zeros((n, 2)))
        self.u, self.v, self.r, self.thrust, self.integral = self.state

    def reset(self, row: int) -> None:
        """Vehicle ``row`` at rest, thrusters off."""
        self.u[row] = self.v[row] = self.r[row] = 0.0
        self.thrust[row] = self.integral[row] = 0.0

    def setpoints(self, surge: np.ndarray, yaw_rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Map normalised actions in [-1, 1] to surge [m/s] and yaw-rate [rad/s] set-points."""
        u_ref, r_ref = np.empty(len(surge)), np.empty(len(surge))
        _setpoints(surge, yaw_rate, *self.limits, u_ref, r_ref)
        return u_ref, r_ref

    def step(
        self,
        dt: float,
        u_ref: np.ndarray,
        r_ref: np.ndarray,
        u_meas: np.ndarray,
        r_meas: np.ndarray,
        active: np.ndarray | None = None,
    ) -> None:
        """Advance the controller, thrusters and rigid bodies of the ``active`` vehicles by ``dt`` seconds.

        Args:
            dt: Time step [s].
            u_ref: Surge-speed set-points over ground [m/s].
            r_ref: Yaw-rate set-points [rad/s].
            u_meas: Measured surge speeds over ground (DVL) [m/s].
            r_meas: Measured yaw rates (gyro) [rad/s].
            active: Which vehicles move (all if None).
        """
        if active is None:
            active = np.ones(len(self.u), dtype=np.bool_)
        _step(dt, np.asarray(u_ref, dtype=np.float64), np.asarray(r_ref, dtype=np.float64),
              np.asarray(u_meas, dtype=np.float64), np.asarray(r_meas, dtype=np.float64), active, plain(self.params),
              plain(self.state))


@njit(cache=True)
def _setpoints(surge, yaw_rate, max_surge, max_reverse, max_yaw_rate, u_ref, r_ref):  # pragma: no cover - compiled
    for i in range(surge.shape[0]):
        u_ref[i], r_ref[i] = setpoint_one(surge[i], yaw_rate[i], max_surge, max_reverse, max_yaw_rate)


@njit(cache=True)
def setpoint_one(surge, yaw_rate, max_surge, max_reverse, max_yaw_rate):  # pragma: no cover - compiled
    """Surge [m/s] and yaw-rate [rad/s] set-points of one normalised action (see :meth:`SparusII.setpoints`)."""
    return surge * (max_surge if surge >= 0 else max_reverse), yaw_rate * max_yaw_rate


@njit(cache=True)
def _step(dt, u_ref, r_ref, u_meas, r_meas, active, p, s):  # pragma: no cover - compiled
    p, s = VehicleParams(*p), VehicleState(*s)
    for i in range(s.u.shape[0]):
        if active[i]:
            step_one(i, dt, u_ref[i], r_ref[i], u_meas[i], r_meas[i], p, s)


@njit(cache=True)
def step_one(i, dt, u_ref, r_ref, u_meas, r_meas, p, s):  # pragma: no cover - compiled
    """Advance vehicle ``i``'s controller, thrusters and rigid body (``s``: :class:`VehicleState`) by ``dt``
    (see :meth:`SparusII.step`)."""
    thrust, integral = s.thrust, s.integral
    # Feed-forward from the damping model, PI on the measured error.
    e_u, e_r = u_ref - u_meas, r_ref - r_meas
    tau_u = (p.x_u + p.x_uu * abs(u_ref)) * u_ref + p.surge_kp * e_u + p.surge_ki * integral[i, 0]
    tau_r = (p.n_r + p.n_rr * abs(r_ref)) * r_ref + p.yaw_kp * e_r + p.yaw_ki * integral[i, 1]
    mean_req, diff_req = 0.5 * tau_u, tau_r / (2 * p.arm)
    mean, diff = _allocate(mean_req, diff_req, p.thrust_forward, p.thrust_reverse)
    # Conditional integration, loop by loop: a loop's integrator stops only while its own request is
    # cut and its error asks for more in that direction. Freezing both whenever either saturates leaves
    # the yaw loop on feed-forward alone at speed, where surge is given up to turn, and it overshoots.
    if e_u * (mean_req - mean) <= 0.0:
        integral[i, 0] += e_u * dt
    if e_r * (diff_req - diff) <= 0.0:
        integral[i, 1] += e_r * dt
    alpha = 1.0 - math.exp(-dt / p.time_constant)
    t_l = thrust[i, 0] + alpha * (mean - diff - thrust[i, 0])
    t_r = thrust[i, 1] + alpha * (mean + diff - thrust[i, 1])
    thrust[i, 0], thrust[i, 1] = t_l, t_r

    u, v, r = s.u[i], s.v[i], s.r[i]
    mu, mv = p.mass_surge, p.mass_sway
    v_t = v + p.thruster_x * r
    y_t = -2.0 * p.thruster_sway_drag * abs(v_t) * v_t
    du = (t_l + t_r + mv * v * r - (p.x_u + p.x_uu * abs(u)) * u) / mu
    dv = (-mu * u * r - (p.y_v + p.y_vv * abs(v)) * v + y_t) / mv
    dr = (p.arm * (t_r - t_l) - (mv - mu) * u * v - (p.n_r + p.n_rr * abs(r)) * r + p.thruster_x * y_t) / p.inertia_yaw
    s.u[i], s.v[i], s.r[i] = u + du * dt, v + dv * dt, r + dr * dt


@njit(cache=True)
def _allocate(mean, diff, fwd, rev):  # pragma: no cover - compiled
    """Fit the mean and half-difference thrust into the thruster limits.

    Each thruster gives ``mean ± diff`` within ``[-rev, fwd]``. When both do not fit, a mean above
    the middle of that range (at speed ahead) is lowered until the difference fits, but not below the
    middle, the mean that leaves the most room: at speed surge is given up to hold the yaw rate. A
    mean at or below the middle (slow ahead, stopped or astern) is kept, clipped to the range: a slow
    vehicle keeps its surge, and a turn in place stays in place. Whatever difference still does not
    fit is cut, so the vehicle turns only as fast as the room left allows.

    Returns:
        The feasible mean and half-difference.
    """
    room = min(fwd - mean, mean + rev)
    if abs(diff) <= room:
        return mean, diff
    middle = 0.5 * (fwd - rev)  # the mean with the most room for a difference
    if mean > middle:
        mean = max(middle, fwd - abs(diff))
    else:
        mean = min(max(mean, -rev), fwd)
    room = min(fwd - mean, mean + rev)
    return mean, math.copysign(min(abs(diff), room), diff)
