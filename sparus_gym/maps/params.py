"""Generator parameters: the route shared by all families and each family's own, coerced and validated."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from sparus_gym.checks import finite, show
from sparus_gym.maps.model import HULL_RADIUS

__all__ = [
    "HEIGHT_MARGIN",
    "ClutterParams",
    "ColumnsParams",
    "ComposedParams",
    "CurrentsParams",
    "DecoysParams",
    "RocksParams",
    "RouteParams",
    "TrapsParams",
]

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


def _whole_range(r: tuple[float, float], low: int) -> bool:
    """Whether ``r`` is a range of whole numbers ``low <= r[0] <= r[1]``."""
    return all(float(v).is_integer() for v in r) and low <= r[0] <= r[1]


@dataclass(frozen=True)
class ColumnsParams(RouteParams):
    """A breakwater (thesis test 2): 1–3 parallel rows of columns across the route, closed but for a few
    openings.

    Neighbouring columns of a row stand ``gap`` apart: mostly less than the hull's 0.23 m width, all
    far less than the feasibility disc needs. Each row has ``openings`` passable gaps anywhere along
    it, the map's edges included; openings of consecutive rows lie ``stagger`` apart at least, so the
    way through zig-zags. All rows of a map share one angle to the route; the middle row crosses the
    straight route at ``row_x``.

    Attributes:
        rows: Range of the number of rows, drawn per map (whole numbers, 1–3).
        row_x: x where the middle of the rows crosses the straight route [m].
        row_spacing: Range of the distance between consecutive rows, drawn per map [m].
        row_angle: Range of the rows' angle to the map's y axis, drawn per map [deg] (0: square to the
            route).
        diameter: Range of column diameters [m].
        gap: Range of the surface gap between neighbouring columns of a closed stretch [m].
        openings: Range of the number of openings per row (whole numbers, at least 1).
        opening_width: Range of an opening's width [m]; wider than the feasibility disc. The free gap
            is this or up to a column and a gap more (the closed stretch stops at the last column
            that fits before the opening).
        stagger: Openings of consecutive rows lie at least this far apart in y [m].
        column_jitter: Column centres move by up to ± this across their row [m].
        column_height: Column height above the seabed [m]; must be collidable.
    """

    rows: tuple[float, float] = (1.0, 3.0)
    row_x: float = 55.0
    row_spacing: tuple[float, float] = (12.0, 20.0)
    row_angle: tuple[float, float] = (-30.0, 30.0)
    diameter: tuple[float, float] = (0.8, 1.5)
    gap: tuple[float, float] = (0.05, 0.3)
    openings: tuple[float, float] = (1.0, 3.0)
    opening_width: tuple[float, float] = (3.0, 8.0)
    stagger: float = 8.0
    column_jitter: float = 0.3
    column_height: float = 10.0

    def _checks(self) -> list[tuple[bool, str]]:
        (a0, a1), (s0, s1), (d0, d1) = self.row_angle, self.row_spacing, self.diameter
        (g0, g1), (w0, w1) = self.gap, self.opening_width
        tilt = math.tan(math.radians(min(max(abs(a0), abs(a1)), 45.0)))
        # How far from row_x a column can stand: the outer rows, tilted, at the map's top and bottom.
        half_height = self.size[1] / 2 + self.endpoint_jitter  # rows are centred on the straight route
        reach = (self.rows[1] - 1) / 2 * s1 + half_height * tilt + d1 / 2 + self.column_jitter + self.keep_out
        return [
            *super()._checks(),
            (not _whole_range(self.rows, 1) or self.rows[1] > 3,
             f"rows must be whole numbers 1 <= low <= high <= 3, got {self.rows}"),
            (not 0 < s0 <= s1, f"row_spacing must satisfy 0 < low <= high, got {self.row_spacing}"),
            (not -45 <= a0 <= a1 <= 45, f"row_angle must satisfy -45 <= low <= high <= 45, got {self.row_angle}"),
            (
                self.row_x - reach < self.start[0] or self.row_x + reach > self.goal[0],
                "rows must lie between start and goal, keep_out clear of both, at their widest spacing and angle",
            ),
            (not 0 < d0 <= d1, f"diameter must satisfy 0 < low <= high, got {self.diameter}"),
            (not 0 < g0 <= g1, f"gap must satisfy 0 < low <= high, got {self.gap}"),
            (not _whole_range(self.openings, 1),
             f"openings must be whole numbers 1 <= low <= high, got {self.openings}"),
            (
                not 2 * self.clearance < w0 <= w1,
                f"opening_width must satisfy 2 * clearance = {2 * self.clearance:g} < low <= high, "
                f"got {self.opening_width}",
            ),
            (self.stagger < 0, f"stagger must be >= 0, got {self.stagger}"),
            (self.column_jitter < 0, f"column_jitter must be >= 0, got {self.column_jitter}"),
            (
                self.rows[1] > 1 and s0 <= d1 + 2 * self.column_jitter + 2 * self.clearance,
                "row_spacing must leave the feasibility disc room between rows: "
                f"> largest diameter + 2 * column_jitter + 2 * clearance, got {self.row_spacing}",
            ),
            (
                self.column_height <= self.altitude - self.hull_radius,
                f"column_height must be > altitude - hull radius = {self.altitude - self.hull_radius:g} m",
            ),
        ]


@dataclass(frozen=True)
class TrapsParams(RocksParams):
    """Concave formations (U, L and V bays, dead ends) among scattered rocks.

    Each formation is built of walls, either of overlapping rock blobs or of columns too close for the
    hull; in its own frame its mouth faces -x. The first formation sits on the straight route, which it
    blocks; ``facing_start`` of them open towards the start, the others face any way. The rocks
    parameters (inherited) place the scattered rocks.

    Attributes:
        traps: Range of the number of formations (whole numbers, at least 1).
        depth: Range of a formation's depth, mouth to back [m].
        width: Range of its mouth's width [m]; the narrowest is about two of the hull's turning
            circles at full surge (2.9 m across).
        depth_ratio: A formation is at most this many times as deep as its mouth is wide.
        facing_start: Fraction of formations that open towards the start (within ± 30°).
        column_walls: Fraction of formations walled with columns rather than rocks.
        wall_size: Range of the diameter of a wall's rock blobs or columns [m].
        wall_gap: Range of the surface gap between a column wall's columns [m].
        wall_height: Range of the height of a formation's walls [m]; collidable.
        spread: Formations' reference points lie at least this far apart [m].
    """

    band: tuple[float, float] = (25.0, 95.0)
    density: float = 3.0
    line_fraction: float = 0.0
    traps: tuple[float, float] = (1.0, 3.0)
    depth: tuple[float, float] = (8.0, 30.0)
    width: tuple[float, float] = (5.0, 14.0)
    depth_ratio: float = 3.0
    facing_start: float = 0.7
    column_walls: float = 0.5
    wall_size: tuple[float, float] = (1.0, 2.0)
    wall_gap: tuple[float, float] = (0.05, 0.2)
    wall_height: tuple[float, float] = (5.0, 10.0)
    spread: float = 22.0

    def _checks(self) -> list[tuple[bool, str]]:
        keel = self.altitude - self.hull_radius
        (d0, d1), (w0, w1), (z0, z1), (g0, g1), (h0, h1) = (self.depth, self.width, self.wall_size, self.wall_gap,
                                                            self.wall_height)
        return [
            *super()._checks(),
            (not _whole_range(self.traps, 1), f"traps must be whole numbers 1 <= low <= high, got {self.traps}"),
            (not 0 < d0 <= d1, f"depth must satisfy 0 < low <= high, got {self.depth}"),
            (not 0 < w0 <= w1, f"width must satisfy 0 < low <= high, got {self.width}"),
            (not self.depth_ratio * w0 >= d0,
             f"depth_ratio * width's low ({self.depth_ratio * w0:g}) must reach depth's low ({d0:g})"),
            (not 0 <= self.facing_start <= 1, f"facing_start must be in [0, 1], got {self.facing_start}"),
            (not 0 <= self.column_walls <= 1, f"column_walls must be in [0, 1], got {self.column_walls}"),
            (not 0 < z0 <= z1, f"wall_size must satisfy 0 < low <= high, got {self.wall_size}"),
            (not 0 < g0 <= g1, f"wall_gap must satisfy 0 < low <= high, got {self.wall_gap}"),
            (not keel + HEIGHT_MARGIN < h0 <= h1,
             f"wall_height must satisfy {keel + HEIGHT_MARGIN:g} < low <= high (collidable), got {self.wall_height}"),
            (self.spread < 0, f"spread must be >= 0, got {self.spread}"),
        ]


@dataclass(frozen=True)
class CurrentsParams(RocksParams):
    """Rocks and piles under a strong current (0.3–0.6 m/s in any direction, with the env's slow
    variation about it), stored as the map's current.

    Attributes:
        density: Rocks per 1000 m² of the band (inherited rocks parameters place them).
        pile_density: Piles (columns of ``pile_diameter``) per 1000 m² of the band.
        pile_diameter: Range of the piles' diameters [m].
        pile_height: The piles' height [m]; collidable.
        current_speed: Range of the current's mean speed [m/s].
        track_speed: Speed over ground along its heading of the vehicle heading for the goal whose
            drifted track half of the line rocks block (the Sparus II's full ahead) [m/s].
    """

    density: float = 8.0
    line_fraction: float = 0.5
    line_width: float = 4.0  # the current carries a vehicle heading for the goal off the straight line
    pile_density: float = 4.0
    pile_diameter: tuple[float, float] = (0.8, 1.5)
    pile_height: float = 10.0
    current_speed: tuple[float, float] = (0.3, 0.6)
    track_speed: float = 1.0

    def _checks(self) -> list[tuple[bool, str]]:
        (p0, p1), (c0, c1) = self.pile_diameter, self.current_speed
        return [
            *super()._checks(),
            (self.pile_density < 0, f"pile_density must be >= 0, got {self.pile_density}"),
            (not self.track_speed > 0, f"track_speed must be > 0, got {self.track_speed}"),
            (not 0 < p0 <= p1, f"pile_diameter must satisfy 0 < low <= high, got {self.pile_diameter}"),
            (
                self.pile_height <= self.altitude - self.hull_radius,
                f"pile_height must be > altitude - hull radius = {self.altitude - self.hull_radius:g} m",
            ),
            (not 0 <= c0 <= c1 < 1.0,
             f"current_speed must satisfy 0 <= low <= high < 1 m/s, got {self.current_speed}"),
        ]


@dataclass(frozen=True)
class ClutterParams(RouteParams):
    """A dense field of tall rocks (rocks as the ``rocks`` family draws them) with passages down to
    ``passage``.

    Rocks are placed one by one where their bounding discs keep ``passage`` from every rock already
    placed, until the density is reached or no room is left, so every gap is at least that wide.

    Attributes:
        band: Rocks' centres lie in this x range [m] (and anywhere in y).
        density: Range of rocks per 1000 m² of the band, drawn per map.
        rock_size: Range of the diameter of the disc bounding a rock [m].
        rock_height: Range of rock heights above the seabed [m]; all collidable.
        passage: Narrowest gap between the bounding discs of two rocks [m].
    """

    band: tuple[float, float] = (15.0, 100.0)
    density: tuple[float, float] = (15.0, 25.0)
    rock_size: tuple[float, float] = (0.6, 3.0)
    rock_height: tuple[float, float] = (5.0, 10.0)
    passage: float = 2.0

    def _checks(self) -> list[tuple[bool, str]]:
        keel = self.altitude - self.hull_radius
        (b0, b1), (d0, d1), (s0, s1), (h0, h1) = self.band, self.density, self.rock_size, self.rock_height
        return [
            *super()._checks(),
            (not 0 <= b0 < b1 <= self.size[0], f"band must satisfy 0 <= low < high <= width, got {self.band}"),
            (not 0 < d0 <= d1, f"density must satisfy 0 < low <= high, got {self.density}"),
            (not 0 < s0 <= s1, f"rock_size must satisfy 0 < low <= high, got {self.rock_size}"),
            (not keel + HEIGHT_MARGIN < h0 <= h1,
             f"rock_height must satisfy {keel + HEIGHT_MARGIN:g} < low <= high (collidable), got {self.rock_height}"),
            (self.passage <= 2 * self.clearance,
             f"passage must be > 2 * clearance = {2 * self.clearance:g} m (else no map is feasible), "
             f"got {self.passage}"),
        ]


@dataclass(frozen=True)
class DecoysParams(RocksParams):
    """Rocks, most of them below the keel: the sonar sees them all, only the tall ones collide.

    The rocks parameters with more, mostly low rocks: 14 per 1000 m², 70 % below the keel, half of them
    along the straight route.
    """

    density: float = 14.0
    low_fraction: float = 0.7
    line_fraction: float = 0.5


@dataclass(frozen=True)
class ComposedParams(RocksParams):
    """For training only: layouts composed of 2–5 elements, walls, rows of piles and clusters of rocks,
    each of a random kind, angle, spacing and scale, around the route, among a few scattered rocks,
    some maps under a current of their own. No evaluation suite draws them.

    The first element stands on the straight route, the others within ``offset`` of it. A wall is a
    polyline of straight segments, each either a solid slab or rubble (overlapping rock blobs, as the
    traps' rock walls); a row of piles has one gap between neighbours, closed to the route or a
    passage, and a few openings; a cluster is rocks scattered over an ellipse. The rocks parameters
    (inherited) place the scattered rocks, and their ``rock_size``, ``rock_height`` and
    ``low_fraction`` also make the clusters' rocks.

    Attributes:
        band: Elements' and scattered rocks' centres lie in this x range [m].
        density: Scattered rocks per 1000 m² of the band.
        elements: Range of the number of elements (whole numbers, at least 1).
        kind_weights: Relative odds of an element being a wall, a row of piles and a cluster of rocks.
        offset: Elements but the first are centred within ± this of the straight route [m].
        angle: Range of an element's angle to the map's y axis [deg] (0: a wall or row square to the
            route, a cluster long across it).
        length: Range of a wall's or a row's length along it, end to end [m].
        wall_segments: Range of the number of a wall's straight segments (whole numbers, at least 1).
        wall_turn: Range of the turn, either way, between a wall's consecutive segments [deg].
        solid_walls: Fraction of walls that are solid slabs rather than rubble.
        wall_size: Range of a rubble wall's blob diameter and of a slab's thickness [m].
        pile_diameter: Range of the piles' diameters [m].
        pile_gap: Range of the surface gap between neighbouring piles, drawn per row [m]: under
            ``2 * clearance`` the row is closed but for its openings, over it a passage.
        pile_jitter: Pile centres move by up to ± this across their row [m].
        openings: Range of the number of openings per row (whole numbers, at least 0).
        opening_width: Range of an opening's width [m]; wider than the feasibility disc.
        cluster_radius: Range of a cluster's half-length along its angle [m].
        cluster_aspect: Range of a cluster's half-width over its half-length.
        cluster_rocks: Range of the number of rocks in a cluster (whole numbers, at least 1).
        height: Range of the height of walls and piles [m]; collidable.
        current_fraction: Fraction of maps with a current of their own; the others take the env's.
        current_speed: Range of that current's speed [m/s], in any direction (the currents family's).
    """

    band: tuple[float, float] = (20.0, 95.0)
    density: float = 2.0
    line_fraction: float = 0.0
    elements: tuple[float, float] = (2.0, 5.0)
    kind_weights: tuple[float, float, float] = (1.0, 1.0, 1.0)
    offset: float = 12.0
    angle: tuple[float, float] = (-90.0, 90.0)
    length: tuple[float, float] = (6.0, 30.0)
    wall_segments: tuple[float, float] = (1.0, 3.0)
    wall_turn: tuple[float, float] = (30.0, 120.0)
    solid_walls: float = 0.5
    wall_size: tuple[float, float] = (0.5, 2.0)
    pile_diameter: tuple[float, float] = (0.5, 1.5)
    pile_gap: tuple[float, float] = (0.05, 3.0)
    pile_jitter: float = 0.3
    openings: tuple[float, float] = (0.0, 2.0)
    opening_width: tuple[float, float] = (3.0, 8.0)
    cluster_radius: tuple[float, float] = (3.0, 10.0)
    cluster_aspect: tuple[float, float] = (0.3, 1.0)
    cluster_rocks: tuple[float, float] = (4.0, 15.0)
    height: tuple[float, float] = (5.0, 10.0)
    current_fraction: float = 0.3
    current_speed: tuple[float, float] = (0.3, 0.6)

    def _checks(self) -> list[tuple[bool, str]]:
        keel = self.altitude - self.hull_radius
        (a0, a1), (l0, l1), (t0, t1) = self.angle, self.length, self.wall_turn
        (z0, z1), (p0, p1), (g0, g1) = self.wall_size, self.pile_diameter, self.pile_gap
        (w0, w1), (r0, r1), (e0, e1) = self.opening_width, self.cluster_radius, self.cluster_aspect
        (h0, h1), (c0, c1) = self.height, self.current_speed
        return [
            *super()._checks(),
            (not _whole_range(self.elements, 1),
             f"elements must be whole numbers 1 <= low <= high, got {self.elements}"),
            (min(self.kind_weights) < 0 or not sum(self.kind_weights) > 0,
             f"kind_weights (wall, piles, rocks) must be >= 0 and not all 0, got {self.kind_weights}"),
            (self.offset < 0, f"offset must be >= 0, got {self.offset}"),
            (not -90 <= a0 <= a1 <= 90, f"angle must satisfy -90 <= low <= high <= 90, got {self.angle}"),
            (not 0 < l0 <= l1, f"length must satisfy 0 < low <= high, got {self.length}"),
            (not _whole_range(self.wall_segments, 1),
             f"wall_segments must be whole numbers 1 <= low <= high, got {self.wall_segments}"),
            (not 0 <= t0 <= t1 <= 180, f"wall_turn must satisfy 0 <= low <= high <= 180, got {self.wall_turn}"),
            (not 0 <= self.solid_walls <= 1, f"solid_walls must be in [0, 1], got {self.solid_walls}"),
            (not 0 < z0 <= z1, f"wall_size must satisfy 0 < low <= high, got {self.wall_size}"),
            (not 0 < p0 <= p1, f"pile_diameter must satisfy 0 < low <= high, got {self.pile_diameter}"),
            (not 0 < g0 <= g1, f"pile_gap must satisfy 0 < low <= high, got {self.pile_gap}"),
            (self.pile_jitter < 0, f"pile_jitter must be >= 0, got {self.pile_jitter}"),
            (not _whole_range(self.openings, 0),
             f"openings must be whole numbers 0 <= low <= high, got {self.openings}"),
            (not 2 * self.clearance < w0 <= w1,
             f"opening_width must satisfy 2 * clearance = {2 * self.clearance:g} < low <= high, "
             f"got {self.opening_width}"),
            (not 0 < r0 <= r1, f"cluster_radius must satisfy 0 < low <= high, got {self.cluster_radius}"),
            (not 0 < e0 <= e1 <= 1, f"cluster_aspect must satisfy 0 < low <= high <= 1, got {self.cluster_aspect}"),
            (not _whole_range(self.cluster_rocks, 1),
             f"cluster_rocks must be whole numbers 1 <= low <= high, got {self.cluster_rocks}"),
            (not keel + HEIGHT_MARGIN < h0 <= h1,
             f"height must satisfy {keel + HEIGHT_MARGIN:g} < low <= high (collidable), got {self.height}"),
            (not 0 <= self.current_fraction <= 1,
             f"current_fraction must be in [0, 1], got {self.current_fraction}"),
            (not 0 <= c0 <= c1 < 1.0,
             f"current_speed must satisfy 0 <= low <= high < 1 m/s, got {self.current_speed}"),
        ]
