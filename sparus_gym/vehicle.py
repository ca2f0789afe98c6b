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
saturate (reverse thrust is weaker, and yaw takes priority over surge when both cannot be met) and
follow their commands with a first-order lag. The controller turns surge-speed and yaw-rate
set-points into thruster commands with feed-forward from the damping model plus PI feedback on the
DVL and gyro readings.
"""

from __future__ import annotations

import math

from .config import VehicleConfig

__all__ = ["SparusII"]


class SparusII:
    """State and dynamics of one vehicle, integrated with semi-implicit Euler at the physics rate.

    Scalar maths in plain Python floats: a handful of operations per step is faster than numpy.

    Args:
        config: Vehicle parameters.
    """

    def __init__(self, config: VehicleConfig) -> None:
        self.config = config
        self.u = self.v = self.r = 0.0  # velocity relative to the water, body frame [m/s, m/s, rad/s]
        self.thrust = [0.0, 0.0]  # actual thrust of the left and right thrusters [N]
        self._integral = [0.0, 0.0]  # PI integrators of the surge and yaw loops

    def setpoints(self, surge: float, yaw_rate: float) -> tuple[float, float]:
        """Map a normalised action in [-1, 1]² to surge [m/s] and yaw-rate [rad/s] set-points."""
        c = self.config
        u_ref = surge * c.max_surge if surge >= 0 else surge * c.max_reverse
        return u_ref, yaw_rate * c.max_yaw_rate

    def step(self, dt: float, u_ref: float, r_ref: float, u_meas: float, r_meas: float) -> None:
        """Advance the controller, thrusters and rigid body by ``dt`` seconds.

        Args:
            dt: Time step [s].
            u_ref: Surge-speed set-point over ground [m/s].
            r_ref: Yaw-rate set-point [rad/s].
            u_meas: Measured surge speed over ground (DVL) [m/s].
            r_meas: Measured yaw rate (gyro) [rad/s].
        """
        c = self.config
        xl, yl, nl = c.damping_linear
        xq, yq, nq = c.damping_quadratic
        # Feed-forward from the damping model, PI on the measured error.
        e_u, e_r = u_ref - u_meas, r_ref - r_meas
        tau_u = (xl + xq * abs(u_ref)) * u_ref + c.surge_gains[0] * e_u + c.surge_gains[1] * self._integral[0]
        tau_r = (nl + nq * abs(r_ref)) * r_ref + c.yaw_gains[0] * e_r + c.yaw_gains[1] * self._integral[1]
        mean, diff, saturated = _allocate(0.5 * tau_u, tau_r / (2 * c.thruster_arm), c)
        if not saturated:  # conditional integration: no wind-up while the thrusters saturate
            self._integral[0] += e_u * dt
            self._integral[1] += e_r * dt
        cmd_l, cmd_r = mean - diff, mean + diff
        alpha = 1.0 - math.exp(-dt / c.thruster_time_constant)
        t_l = self.thrust[0] + alpha * (cmd_l - self.thrust[0])
        t_r = self.thrust[1] + alpha * (cmd_r - self.thrust[1])
        self.thrust = [t_l, t_r]

        u, v, r = self.u, self.v, self.r
        mu, mv, iz = c.mass_surge, c.mass_sway, c.inertia_yaw
        v_t = v + c.thruster_x * r
        y_t = -2.0 * c.thruster_sway_drag * abs(v_t) * v_t
        du = (t_l + t_r + mv * v * r - (xl + xq * abs(u)) * u) / mu
        dv = (-mu * u * r - (yl + yq * abs(v)) * v + y_t) / mv
        dr = (c.thruster_arm * (t_r - t_l) - (mv - mu) * u * v - (nl + nq * abs(r)) * r + c.thruster_x * y_t) / iz
        self.u, self.v, self.r = u + du * dt, v + dv * dt, r + dr * dt



def _allocate(mean: float, diff: float, c: VehicleConfig) -> tuple[float, float, bool]:
    """Fit the mean and half-difference thrust into the thruster limits, yaw first.

    Each thruster gives ``mean ± diff`` within ``[-reverse, forward]``. When both cannot be met, a fast
    vehicle gives up surge thrust to keep yaw authority (down to the mean that leaves the most room),
    while a slow one keeps its surge and turns only as fast as the remaining room allows — a turn in
    place stays in place.

    Returns:
        The feasible mean and half-difference, and whether the request was cut.
    """
    fwd, rev = c.thrust_forward, c.thrust_reverse
    room = min(fwd - mean, mean + rev)
    if abs(diff) <= room:
        return mean, diff, False
    middle = 0.5 * (fwd - rev)  # the mean with the most room for a difference
    if mean > middle:
        mean = max(middle, fwd - abs(diff))
    else:
        mean = min(max(mean, -rev), fwd)
    room = min(fwd - mean, mean + rev)
    return mean, math.copysign(min(abs(diff), room), diff), True
