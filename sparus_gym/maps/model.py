"""The data model of a map: obstacles, start, goal, current and the map itself, with the seed ranges."""

from __future__ import annotations

from dataclasses import dataclass

from sparus_gym.config import VehicleConfig

__all__ = [
    "EVAL_SEED_RANGE",
    "HULL_RADIUS",
    "TRAIN_SEED_RANGE",
    "VALIDATION_SEED_RANGE",
    "Circle",
    "Current",
    "Goal",
    "Map",
    "MapError",
    "Obstacle",
    "Point",
    "Polygon",
    "Start",
]

#: Hull radius [m] of the default vehicle (``VehicleConfig().hull_radius``), for callers without a vehicle config.
HULL_RADIUS = VehicleConfig().hull_radius
#: Map seeds the environment draws for training episodes, ``[low, high)``.
TRAIN_SEED_RANGE = (0, 1_000_000_000)
#: Map seeds reserved for validation suites (model selection during training), ``[low, high)``.
VALIDATION_SEED_RANGE = (1_000_000_000, 1_100_000_000)
#: Map seeds reserved for evaluation suites, ``[low, high)``.
EVAL_SEED_RANGE = (2_000_000_000, 2_100_000_000)

Point = tuple[float, float]


class MapError(ValueError):
    """A map, suite or polygon is malformed; the message names the source and the problem."""


@dataclass(frozen=True)
class Circle:
    """A vertical cylinder (a column or a round stone).

    Attributes:
        x: Centre x [m].
        y: Centre y [m].
        radius: Radius [m].
        height: Height above the seabed [m].
    """

    x: float
    y: float
    radius: float
    height: float


@dataclass(frozen=True)
class Polygon:
    """A vertical prism over a simple polygon; build it with :func:`~sparus_gym.maps.make_polygon`.

    Attributes:
        points: Outline vertices, counter-clockwise.
        height: Height above the seabed [m].
        parts: Convex pieces that tile the outline without overlapping, each counter-clockwise;
            physics, sonar and rasterisation use only these.
    """

    points: tuple[Point, ...]
    height: float
    parts: tuple[tuple[Point, ...], ...]


Obstacle = Circle | Polygon


@dataclass(frozen=True)
class Start:
    """Start pose: position [m] and heading [rad, 0 = +x, counter-clockwise]."""

    x: float
    y: float
    heading: float


@dataclass(frozen=True)
class Goal:
    """Goal circle: centre [m] and radius [m]; reaching the circle ends the episode."""

    x: float
    y: float
    radius: float


@dataclass(frozen=True)
class Current:
    """Uniform water current: speed [m/s] and the direction the water flows to [rad]."""

    speed: float
    direction: float


@dataclass(frozen=True)
class Map:
    """A world: its size, the vehicle's altitude, the route and the obstacles.

    Attributes:
        name: Map name.
        size: Width and height of the world ``[0, w] x [0, h]`` [m].
        altitude: Vehicle altitude above the flat seabed [m].
        start: Start pose.
        goal: Goal circle.
        obstacles: Circles and polygons; may overlap each other.
        current: Water current, or None to let the environment choose.
        description: Free text.
    """

    name: str
    size: tuple[float, float]
    altitude: float
    start: Start
    goal: Goal
    obstacles: tuple[Obstacle, ...]
    current: Current | None = None
    description: str = ""

    def collidable(self, obstacle: Obstacle, hull_radius: float = HULL_RADIUS) -> bool:
        """Whether the hull's keel (``altitude - hull_radius`` above the seabed) would touch ``obstacle``."""
        return obstacle.height > self.altitude - hull_radius
