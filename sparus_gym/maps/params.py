"""Generator parameters: the route shared by all families and each family's own, coerced and validated."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ..validation import finite, show
from .model import HULL_RADIUS

__all__ = ["HEIGHT_MARGIN", "ColumnsParams", "RocksParams", "RouteParams"]

# Generated rock heights keep this far from the keel height, so that small depth changes of the
# vehicle do not flip whether a rock is collidable.
HEIGHT_MARGIN = 0.25


def _coerce(name: str, value: Any, default: Any) -> Any:
    """``value`` converted to the type of the field's ``default`` (int, float or tuple of floats)."""
    if isinstance(default, tuple):
        items = [finite(v) for v in value] if isinstance(value, list | tuple) else []
        if len(items) != len(default) or None in items:
            raise ValueError(f"{name} must be a list of {len(default)} finite numbers, got {show(value)}")
        return tuple(items)
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{name} must be an integer, got {show(value)}")
        return value
    x = finite(value)
    if x is None:
        raise ValueError(f"{name} must be a finite number, got {show(value)}")
    return x


@dataclass(frozen=True)
class RouteParams:
    """World and route shared by the generators; lists are accepted for tuples.

    Attributes:
        size: World width and height [m].
        altitude: Vehicle altitude above the seabed [m].
        start: Nominal start position [m]; the route runs towards +x.
        goal: Nominal goal centre [m].
        goal_radius: Goal circle radius [m].
        endpoint_jitter: Start and goal y are drawn uniformly within ± this [m].
        heading_jitter_deg: Start heading is drawn uniformly within ± this around +x [deg].
        keep_out: Obstacles stay at least this far from the start and goal [m].
        clearance: Radius of the disc that must fit along some path for a map to be kept [m].
        hull_radius: The vehicle's hull radius [m]: its keel, ``altitude - hull_radius``, decides which
            obstacles are collidable. Not a map parameter: :func:`~sparus_gym.maps.map_params` takes it
            from the caller's vehicle config.
    """

    size: tuple[float, float] = (120.0, 60.0)
    altitude: float = 4.0
    start: tuple[float, float] = (5.0, 30.0)
    goal: tuple[float, float] = (110.0, 30.0)
    goal_radius: float = 2.0
    endpoint_jitter: float = 2.0
    heading_jitter_deg: float = 5.0
    keep_out: float = 5.0
    clearance: float = 0.6
    hull_radius: float = HULL_RADIUS

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _coerce(f.name, getattr(self, f.name), f.default))
        for bad, message in self._checks():
            if bad:
                raise ValueError(f"{type(self).__name__}: {message}")

    def _checks(self) -> list[tuple[bool, str]]:
        """(violated, message) pairs; all are evaluated, so none may raise on bad values of another."""
        w, h = self.size
        j = self.endpoint_jitter
        return [
            (min(w, h) <= 0, f"size must be positive, got {self.size}"),
            (self.altitude <= 0, f"altitude must be > 0, got {self.altitude}"),
            (j < 0, f"endpoint_jitter must be >= 0, got {j}"),
            (
                not 0 < self.start[0] < w or not j < self.start[1] < h - j,
                "start ± endpoint_jitter must lie inside the map",
            ),
            (
                not 0 < self.goal[0] <= w or not j < self.goal[1] < h - j,
                "goal ± endpoint_jitter must lie inside the map",
            ),
            (self.start[0] >= self.goal[0], "the route must run towards +x (start x < goal x)"),
            (self.goal_radius <= 0, f"goal_radius must be > 0, got {self.goal_radius}"),
            (
                not 0 <= self.heading_jitter_deg <= 90,
                f"heading_jitter_deg must be in [0, 90], got {self.heading_jitter_deg}",
            ),
            (self.keep_out < 0, f"keep_out must be >= 0, got {self.keep_out}"),
            (self.hull_radius <= 0, f"hull_radius must be > 0, got {self.hull_radius}"),
            (
                self.clearance < self.hull_radius,
                f"clearance must be >= the hull radius {self.hull_radius}, got {self.clearance}",
            ),
        ]


@dataclass(frozen=True)
class RocksParams(RouteParams):
    """Stones on the seabed (thesis test 1) between start and goal.

    Each rock is 1–3 overlapping convex blobs (each the hull of 5–9 points around a centre) inside a
    disc of diameter ``rock_size``, all of one height; the map stores every blob as its own convex
    :class:`~sparus_gym.maps.Polygon`, so each Polygon's parts exactly tile its outline.

    Attributes:
        band: Rocks' centres lie in this x range [m] (and anywhere in y).
        density: Rocks per 1000 m² of the band; the default gives 41 rocks in 85 m x 60 m.
        rock_size: Range of the diameter of the disc bounding a rock [m].
        rock_height: Range of rock heights above the seabed [m].
        low_fraction: Fraction of rocks lower than the keel (``altitude - hull radius``), which the
            vehicle passes over; the others are taller than it.
        line_fraction: Fraction of rocks centred near the straight start→goal line, so that the
            straight route is blocked.
        line_width: Those rocks lie within ± this of the line [m].
    """

    band: tuple[float, float] = (15.0, 100.0)
    density: float = 8.0
    rock_size: tuple[float, float] = (0.5, 4.0)
    rock_height: tuple[float, float] = (0.5, 10.0)
    low_fraction: float = 0.3
    line_fraction: float = 0.3
    line_width: float = 2.0

    def _checks(self) -> list[tuple[bool, str]]:
        keel = self.altitude - self.hull_radius
        (b0, b1), (s0, s1), (h0, h1) = self.band, self.rock_size, self.rock_height
        return [
            *super()._checks(),
            (
                not 0 <= b0 < b1 <= self.size[0],
                f"band must satisfy 0 <= low < high <= width, got {self.band}",
            ),
            (self.density <= 0, f"density must be > 0, got {self.density}"),
            (not 0 < s0 <= s1, f"rock_size must satisfy 0 < low <= high, got {self.rock_size}"),
            (not 0 < h0 <= h1, f"rock_height must satisfy 0 < low <= high, got {self.rock_height}"),
            (not 0 <= self.low_fraction < 1, f"low_fraction must be in [0, 1), got {self.low_fraction}"),
            (
                self.low_fraction > 0 and h0 >= keel - HEIGHT_MARGIN,
                f"rock_height low end must be < {keel - HEIGHT_MARGIN:g} m for low rocks to exist, got {h0}",
            ),
            (
                h1 <= keel + HEIGHT_MARGIN,
                f"rock_height high end must be > {keel + HEIGHT_MARGIN:g} m, got {h1}",
            ),
            (not 0 <= self.line_fraction <= 1, f"line_fraction must be in [0, 1], got {self.line_fraction}"),
            (self.line_width < 0, f"line_width must be >= 0, got {self.line_width}"),
        ]


@dataclass(frozen=True)
class ColumnsParams(RouteParams):
    """A breakwater of aligned columns across the route (thesis test 2).

    Each row is perpendicular to the x axis and spans the whole map height. Even rows put a column
    on the straight start→goal line, odd rows a gap (half a spacing offset), so no straight lane
    crosses every row.

    Attributes:
        rows: Number of rows, 1–3.
        row_x: x of the middle of the rows [m].
        row_spacing: Distance between rows [m].
        diameter: Range of column diameters [m].
        spacing: Nominal centre-to-centre spacing along a row [m].
        min_gap: Smallest free gap between neighbouring columns [m]; wider than the vehicle and
            than the feasibility disc.
        column_jitter: Column centres move by up to ± this in x and the spacing by ± this [m].
        column_height: Column height above the seabed [m]; must be collidable.
    """

    rows: int = 1
    row_x: float = 55.0
    row_spacing: float = 15.0
    diameter: tuple[float, float] = (0.8, 1.5)
    spacing: float = 4.0
    min_gap: float = 1.5
    column_jitter: float = 0.3
    column_height: float = 10.0

    def _checks(self) -> list[tuple[bool, str]]:
        half = (self.rows - 1) / 2 * self.row_spacing
        reach = self.diameter[1] / 2 + self.column_jitter + self.keep_out
        return [
            *super()._checks(),
            (not 1 <= self.rows <= 3, f"rows must be 1, 2 or 3, got {self.rows}"),
            (self.row_spacing <= 0, f"row_spacing must be > 0, got {self.row_spacing}"),
            (
                self.row_x - half - reach < self.start[0] or self.row_x + half + reach > self.goal[0],
                "rows must lie between start and goal, at least keep_out clear of both",
            ),
            (
                not 0 < self.diameter[0] <= self.diameter[1],
                f"diameter must satisfy 0 < low <= high, got {self.diameter}",
            ),
            (self.spacing <= 0, f"spacing must be > 0, got {self.spacing}"),
            (
                self.min_gap <= 2 * self.hull_radius,
                f"min_gap must be > the vehicle width {2 * self.hull_radius:g} m, got {self.min_gap}",
            ),
            (
                self.min_gap <= 2 * self.clearance,
                f"min_gap must be > 2 * clearance = {2 * self.clearance:g} m (else no map is feasible), "
                f"got {self.min_gap}",
            ),
            (self.column_jitter < 0, f"column_jitter must be >= 0, got {self.column_jitter}"),
            (
                self.rows > 1 and self.row_spacing <= self.diameter[1] + 2 * self.column_jitter + self.min_gap,
                "row_spacing must exceed the largest diameter + 2 * column_jitter + min_gap",
            ),
            (
                self.column_height <= self.altitude - self.hull_radius,
                f"column_height must be > altitude - hull radius = {self.altitude - self.hull_radius:g} m",
            ),
        ]
