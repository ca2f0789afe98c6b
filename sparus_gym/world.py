"""The pymunk world: static collidable obstacles and the Sparus II hull as a capsule."""

from __future__ import annotations

import pymunk

from .config import VehicleConfig
from .maps import Circle, Map

__all__ = ["World"]

_VEHICLE, _OBSTACLE = 1, 2
_HULL_CATEGORY = 0b10
_OBSTACLES_ONLY = pymunk.ShapeFilter(mask=pymunk.ShapeFilter.ALL_MASKS() ^ _HULL_CATEGORY)


class World:
    """A fresh pymunk ``Space`` holding the collidable obstacles of a map and the vehicle hull.

    Build one per episode: Chipmunk caches contact impulses between steps, and only a fresh space
    replays identically. Obstacles lower than the hull's keel are left out — the vehicle passes over
    them (the sonar still sees them). The hull moves with the velocity the vehicle model computes;
    pymunk integrates the pose and reports contacts.

    Args:
        world_map: The true map.
        vehicle: Hull dimensions.
        pose: Initial pose ``(x, y, yaw)``.
    """

    def __init__(self, world_map: Map, vehicle: VehicleConfig, pose: tuple[float, float, float]) -> None:
        self.space = pymunk.Space()
        static = self.space.static_body
        for obstacle in world_map.obstacles:
            if not world_map.collidable(obstacle, vehicle.hull_radius):
                continue
            shapes: list[pymunk.Shape]
            if isinstance(obstacle, Circle):
                shapes = [pymunk.Circle(static, obstacle.radius, (obstacle.x, obstacle.y))]
            else:
                shapes = [pymunk.Poly(static, part) for part in obstacle.parts]
            for shape in shapes:
                shape.collision_type = _OBSTACLE
                self.space.add(shape)
        radius = vehicle.hull_radius
        half = vehicle.length / 2 - radius
        mass = vehicle.mass_surge
        self.body = pymunk.Body(mass, pymunk.moment_for_segment(mass, (-half, 0), (half, 0), radius))
        self.body.position = pose[0], pose[1]
        self.body.angle = pose[2]
        self.hull = pymunk.Segment(self.body, (-half, 0), (half, 0), radius)
        self.hull.collision_type = _VEHICLE
        self.hull.filter = pymunk.ShapeFilter(categories=_HULL_CATEGORY)
        self.space.add(self.body, self.hull)
        self.collided = False
        self.space.on_collision(_VEHICLE, _OBSTACLE, begin=self._touch)
        self._axis = [(-half + 2 * half * i / 4, 0.0) for i in range(5)]
        self._radius = radius
        self._reach = vehicle.length / 2  # farthest hull point from the centre, for rotation sweeps
        self.x, self.y, self.yaw = pose
        self._free = 0.0  # distance the hull may still sweep without possibly touching anything

    def _touch(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        self.collided = True

    @property
    def pose(self) -> tuple[float, float, float]:
        """True pose ``(x, y, yaw)``."""
        return self.x, self.y, self.yaw

    def step(self, dt: float, vx: float, vy: float, yaw_rate: float) -> None:
        """Move the hull for ``dt`` seconds at world velocity ``(vx, vy)`` and ``yaw_rate``.

        Far from every obstacle (the sweep since the last :meth:`clearance` stays under it) the pose
        is integrated here exactly as pymunk would (``p += v dt``, no forces act) and the space is not
        stepped; near obstacles pymunk steps and detects contacts.
        """
        self._free -= (abs(vx) + abs(vy) + self._reach * abs(yaw_rate)) * dt
        if self._free > 0.0:
            self.x += vx * dt
            self.y += vy * dt
            self.yaw += yaw_rate * dt
            return
        body = self.body
        body.position = self.x, self.y
        body.angle = self.yaw
        body.velocity = vx, vy
        body.angular_velocity = yaw_rate
        self.space.step(dt)
        (self.x, self.y), self.yaw = body.position, body.angle

    def clearance(self, max_distance: float) -> float:
        """Distance from the hull surface to the nearest collidable obstacle, capped at ``max_distance``.

        Measured from five points along the hull axis minus the hull radius: exact for the nearest
        point of the axis within 2 cm for obstacles at least 0.5 m across.
        """
        body = self.body
        body.position = self.x, self.y
        body.angle = self.yaw
        best = max_distance + self._radius
        # One query from the centre rules out the common case of nothing within reach of the hull.
        half = self._axis[-1][0]
        if self.space.point_query_nearest(body.position, best + half, _OBSTACLES_ONLY) is None:
            best = max_distance
        else:
            for local in self._axis:
                hit = self.space.point_query_nearest(body.local_to_world(local), best, _OBSTACLES_ONLY)
                if hit is not None:
                    best = min(best, hit.distance)
            best = max(best - self._radius, 0.0)
        # Sampling the axis every 0.34 m overestimates the distance to a sharp corner between two
        # samples by up to 0.17 m: the sweep budget keeps that margin.
        self._free = best - 0.2
        return best
