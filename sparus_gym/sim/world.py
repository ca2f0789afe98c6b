"""The pymunk worlds of a batch: static collidable obstacles and the Sparus II hull as a capsule.

pymunk is the collision oracle: near obstacles each env's hull moves in its own pymunk ``Space``
and contacts come from pymunk's callbacks. Far from every obstacle — when the farthest the hull can
sweep in a physics step stays within its exact clearance — the pose is integrated here, exactly as
pymunk would (``p += v dt``, no forces act), for all envs at once, and no space is stepped.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pymunk
from numba import njit

from sparus_gym.config import VehicleConfig
from sparus_gym.jit import plain
from sparus_gym.sim.raycast import ObstacleArrays, ObstacleBatch, ObstacleSet

__all__ = ["HullState", "World"]

_VEHICLE, _OBSTACLE = 1, 2
#: The clearance a sweep must leave, for rounding [m].
_MARGIN = 0.01


class HullState(NamedTuple):
    """The hulls of ``n`` envs as the kernels read and write them: one row per env (``steps`` aside)."""

    x: np.ndarray  # true pose [m]
    y: np.ndarray  # [m]
    yaw: np.ndarray  # [rad], continuous over an episode
    free: np.ndarray  # distance each hull may still sweep without possibly touching anything [m]
    vx: np.ndarray  # world velocity over ground during the last physics step [m/s]
    vy: np.ndarray  # [m/s]
    yaw_start: np.ndarray  # heading at the start of that step [rad]
    near: np.ndarray  # bool: the last move needs a pymunk step
    collided: np.ndarray  # bool: touched a collidable obstacle this episode
    steps: np.ndarray  # (2,) physics steps taken in pymunk and in the free-space integration, for profiling


class World:
    """Hull poses of ``n`` envs, each with a pymunk ``Space`` of its map's collidable obstacles.

    Each episode gets a fresh space: Chipmunk caches contact impulses between steps, and only a
    fresh space replays identically. Obstacles lower than the hull's keel are left out — the vehicle
    passes over them (the sonar still sees them).

    Args:
        vehicle: Hull dimensions.
        n: Number of envs.
    """

    def __init__(self, vehicle: VehicleConfig, n: int = 1) -> None:
        self.radius = vehicle.hull_radius
        self.half = vehicle.length / 2 - self.radius  # half length of the capsule's axis
        self.reach = vehicle.length / 2  # farthest hull point from the centre, for rotation sweeps
        self.mass = vehicle.mass_surge
        #: The arrays of :class:`HullState`, also each under its own name.
        self.state = HullState(x=np.zeros(n), y=np.zeros(n), yaw=np.zeros(n), free=np.zeros(n), vx=np.zeros(n),
                               vy=np.zeros(n), yaw_start=np.zeros(n), near=np.zeros(n, dtype=np.bool_),
                               collided=np.zeros(n, dtype=np.bool_), steps=np.zeros(2, dtype=np.int64))
        (self.x, self.y, self.yaw, self.free, self.vx, self.vy, self.yaw_start, self.near, self.collided,
         self.steps) = self.state
        self.spaces: list[pymunk.Space | None] = [None] * n
        self._bodies: list[pymunk.Body | None] = [None] * n
        self._obstacles: list[ObstacleSet | None] = [None] * n

    def reset(self, row: int, obstacles: ObstacleSet, pose: tuple[float, float, float]) -> None:
        """Env ``row`` starts over among the collidable ``obstacles`` with the hull at ``pose``; its
        fresh space is built when the hull first comes near an obstacle (many episodes never do)."""
        self.spaces[row], self._bodies[row] = None, None
        self._obstacles[row] = obstacles
        self.x[row], self.y[row], self.yaw[row] = pose
        self.free[row] = 0.0
        self.collided[row] = False

    def _build(self, row: int) -> tuple[pymunk.Space, pymunk.Body]:
        """A fresh space of env ``row``'s collidable obstacles and its hull."""
        obstacles = self._obstacles[row]
        space = pymunk.Space()
        static = space.static_body
        for m in np.flatnonzero(obstacles.collidable):  # type: ignore[union-attr]
            shape: pymunk.Shape
            if obstacles.kind[m] == 0:  # type: ignore[union-attr]
                x, y, r = obstacles.bound[m]  # type: ignore[union-attr]
                shape = pymunk.Circle(static, float(r), (float(x), float(y)))
            else:
                shape = pymunk.Poly(static, obstacles.vertex[m, : obstacles.n_vert[m]].tolist())  # type: ignore
            shape.collision_type = _OBSTACLE
            space.add(shape)
        moment = pymunk.moment_for_segment(self.mass, (-self.half, 0), (self.half, 0), self.radius)
        body = pymunk.Body(self.mass, moment)
        hull = pymunk.Segment(body, (-self.half, 0), (self.half, 0), self.radius)
        hull.collision_type = _VEHICLE
        space.add(body, hull)

        def touch(arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
            self.collided[row] = True

        space.on_collision(_VEHICLE, _OBSTACLE, begin=touch)
        self.spaces[row], self._bodies[row] = space, body
        return space, body

    def pose(self, row: int) -> tuple[float, float, float]:
        """True pose ``(x, y, yaw)`` of env ``row``."""
        return float(self.x[row]), float(self.y[row]), float(self.yaw[row])

    def step_near(self, dt: float, r: np.ndarray) -> None:
        """Step in pymunk the hulls that :func:`move_one` marked :attr:`near` an obstacle, at velocity
        (:attr:`vx`, :attr:`vy`) and yaw rate ``r``."""
        vx, vy = self.vx, self.vy
        for i in np.flatnonzero(self.near).tolist():
            space, body = (self.spaces[i], self._bodies[i]) if self.spaces[i] is not None else self._build(i)
            body.position = self.x[i], self.y[i]  # type: ignore[union-attr]
            body.angle = self.yaw[i]  # type: ignore[union-attr]
            body.velocity = vx[i], vy[i]  # type: ignore[union-attr]
            body.angular_velocity = r[i]  # type: ignore[union-attr]
            space.step(dt)  # type: ignore[union-attr]
            (self.x[i], self.y[i]), self.yaw[i] = body.position, body.angle  # type: ignore[union-attr]

    def clearance(self, obstacles: ObstacleBatch, cap: float, row: int = -1) -> np.ndarray:
        """Exact distance from each hull's surface (env ``row``'s alone if given: the others keep their
        values) to the nearest collidable obstacle, capped at ``cap``; renews the hulls' sweep budgets."""
        out = np.empty(len(self.x))
        _clearance(plain(self.state), self.half, self.radius, cap, plain(obstacles.arrays), row, out, _MARGIN)
        return out


@njit(cache=True)
def move_one(i, dt, u, v, r, cx, cy, reach, hull):  # pragma: no cover - compiled
    """World velocity of hull ``i`` (of ``hull``, a :class:`HullState`); integrate its pose if its sweep
    stays inside its budget.

    Returns whether the hull must be stepped in pymunk instead.
    """
    x, y, yaw, free, vx, vy, yaw_start = hull.x, hull.y, hull.yaw, hull.free, hull.vx, hull.vy, hull.yaw_start
    yaw_start[i] = yaw[i]
    c, s = math.cos(yaw[i]), math.sin(yaw[i])
    vx[i] = c * u - s * v + cx
    vy[i] = s * u + c * v + cy
    free[i] -= (abs(vx[i]) + abs(vy[i]) + reach * abs(r)) * dt
    if free[i] <= 0.0:
        return True
    x[i] += vx[i] * dt
    y[i] += vy[i] * dt
    yaw[i] += r * dt
    return False


@njit(cache=True)
def _point_segment(px, py, ax, ay, bx, by):  # pragma: no cover - compiled
    """Distance from point p to segment ab."""
    dx, dy = bx - ax, by - ay
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0.0 else min(max(((px - ax) * dx + (py - ay) * dy) / length2, 0.0), 1.0)
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


@njit(cache=True)
def _segment_convex(ax, ay, bx, by, n, vertex, normal, offset):  # pragma: no cover - compiled
    """Distance from segment ab to a convex part (0 where they meet)."""
    # Cyrus–Beck on the segment: it meets the part if some t in [0, 1] is inside every edge.
    t0, t1 = 0.0, 1.0
    dx, dy = bx - ax, by - ay
    for k in range(n):
        denom = normal[k, 0] * dx + normal[k, 1] * dy
        num = offset[k] - (normal[k, 0] * ax + normal[k, 1] * ay)
        if denom == 0.0:
            if num < 0.0:
                t0, t1 = 1.0, 0.0
                break
        elif denom < 0.0:
            t0 = max(t0, num / denom)
        else:
            t1 = min(t1, num / denom)
    if t0 <= t1:
        return 0.0
    # Apart, the nearest points of two segments include an endpoint of one of them.
    best = np.inf
    for k in range(n):
        px, py = vertex[k, 0], vertex[k, 1]
        qx, qy = vertex[(k + 1) % n, 0], vertex[(k + 1) % n, 1]
        best = min(best, _point_segment(px, py, ax, ay, bx, by), _point_segment(ax, ay, px, py, qx, qy),
                   _point_segment(bx, by, px, py, qx, qy))
    return best


@njit(cache=True)
def _clearance(hull, half, radius, cap, o, row, out, margin):  # pragma: no cover - compiled
    """Each hull's clearance (``hull``: :class:`HullState`) among the obstacles ``o``
    (:class:`~sparus_gym.sim.raycast.ObstacleArrays`) into ``out``; see :meth:`World.clearance`."""
    hull, o = HullState(*hull), ObstacleArrays(*o)
    x, y, yaw, free = hull.x, hull.y, hull.yaw, hull.free
    count, kind, bound, collidable, n_vert = o.n_elem, o.kind, o.bound, o.collidable, o.n_vert
    vertex, normal, offset = o.vertex, o.normal, o.offset
    for i in range(x.shape[0]):
        if row >= 0 and i != row:
            continue
        c, s = math.cos(yaw[i]), math.sin(yaw[i])
        ax, ay, bx, by = x[i] - half * c, y[i] - half * s, x[i] + half * c, y[i] + half * s
        best = cap + radius  # distance from the hull's axis
        for m in range(count[i]):
            if not collidable[i, m]:
                continue
            d = _point_segment(bound[i, m, 0], bound[i, m, 1], ax, ay, bx, by) - bound[i, m, 2]
            if d >= best:  # the bounding circle is already farther: so is the obstacle
                continue
            if kind[i, m] == 1:
                d = _segment_convex(ax, ay, bx, by, n_vert[i, m], vertex[i, m], normal[i, m], offset[i, m])
            best = min(best, d)
        out[i] = max(best - radius, 0.0)
        free[i] = out[i] - margin
