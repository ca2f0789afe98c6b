"""How far the vehicle could go along each of a fan of turns before it meets what the sonar has seen:
the DWA's trajectory rollouts, reduced to the free share of each, which the ``sectors-route-arcs``
observation reads.

From the estimated pose, each arc holds the measured surge (no slower than ``min_speed``) and one of
``count`` yaw rates spread evenly over ``[-max_yaw_rate, max_yaw_rate]``, for ``horizon`` seconds,
and drifts with the current's estimate, as the DWA's rollouts do (:mod:`sparus_gym.planning.move_base`). It is sampled
every ``step`` seconds and blocked at the first sample within ``clearance`` of an occupied cell's
centre of the occupancy grid (:class:`~sparus_gym.sim.memory.OccupancyGrid`) or outside the operating
area. The arcs are geometric: the yaw rate holds from the first instant, where the vehicle needs some
2 s to reach it, and the policy learns that lag from experience.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from sparus_gym.config import ObservationConfig
from sparus_gym.sim.memory import OCCUPIED, OccupancyGrid

__all__ = ["Arcs"]


class Arcs:
    """The free share of each arc of the fan, for a batch of envs.

    Args:
        config: The ``arc_*`` fields: number of arcs, horizon, sample step, clearance, slowest speed.
        max_yaw_rate: The yaw rate of the outermost arcs [rad/s] (the vehicle's full yaw set-point).
    """

    def __init__(self, config: ObservationConfig, max_yaw_rate: float) -> None:
        self.count = config.arc_count
        # Starboard (clockwise, negative yaw rate) to port.
        self.rates = np.linspace(-max_yaw_rate, max_yaw_rate, config.arc_count)
        self.params = np.array([config.arc_horizon, config.arc_step, config.arc_clearance, config.arc_min_speed])

    def observe(self, grid: OccupancyGrid, area: np.ndarray, pose: np.ndarray, surge: np.ndarray,
                current: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Each env's free shares (N, count) into ``out``, on its occupancy ``grid`` and operating ``area``
        (width, height [m]), from the estimated ``pose`` (N, 3), at the measured ``surge`` (N,) [m/s],
        drifting with the ``current`` (N, 2) [m/s], all in the navigation frame."""
        _arcs(grid.cells, grid.shape, grid.resolution, area, pose, surge, current, self.rates, self.params, out)
        return out


@njit(cache=True)
def _arcs(cells, shape, res, area, pose, surge, current, rates, params, out):  # pragma: no cover - compiled
    horizon, step, clearance, min_speed = params[0], params[1], params[2], params[3]
    samples = max(1, math.ceil(horizon / step - 1e-9))
    span = math.ceil(clearance / res)
    reach2 = clearance * clearance
    for e in range(out.shape[0]):
        ny, nx = shape[e, 0], shape[e, 1]
        u = max(surge[e], min_speed)
        cx, cy = current[e, 0], current[e, 1]
        for k in range(rates.shape[0]):
            x, y, yaw = pose[e, 0], pose[e, 1], pose[e, 2]
            free = samples
            for s in range(samples):
                # One step of the unicycle along the arc, the heading at mid-step, plus the drift.
                mid = yaw + 0.5 * rates[k] * step
                x += (u * math.cos(mid) + cx) * step
                y += (u * math.sin(mid) + cy) * step
                yaw += rates[k] * step
                if _blocked(cells[e], ny, nx, res, area[e, 0], area[e, 1], x, y, span, reach2):
                    free = s
                    break
            out[e, k] = free / samples


@njit(cache=True)
def _blocked(cells, ny, nx, res, width, height, x, y, span, reach2):  # pragma: no cover - compiled
    """Whether point (x, y) lies outside the area or within the clearance of an occupied cell's centre."""
    if not (0.0 <= x <= width and 0.0 <= y <= height):
        return True
    i, j = math.floor(y / res), math.floor(x / res)
    for a in range(max(0, i - span), min(ny, i + span + 1)):
        for b in range(max(0, j - span), min(nx, j + span + 1)):
            if cells[a, b] == OCCUPIED:
                dx, dy = (b + 0.5) * res - x, (a + 0.5) * res - y
                if dx * dx + dy * dy <= reach2:
                    return True
    return False
