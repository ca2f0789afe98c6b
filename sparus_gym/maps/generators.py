"""Map generators: the route, rocks and columns drawn from a seed, redrawn until feasible, and cached."""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from sparus_gym.checks import check_keys
from sparus_gym.maps.grid import blocked_cells
from sparus_gym.maps.model import HULL_RADIUS, Circle, Current, Goal, Map, Obstacle, Point, Polygon, Start
from sparus_gym.maps.params import (
    HEIGHT_MARGIN,
    ClutterParams,
    ColumnsParams,
    ComposedParams,
    CurrentsParams,
    DecoysParams,
    RocksParams,
    RouteParams,
    TrapsParams,
)
from sparus_gym.maps.paths import connected, line_blocked
from sparus_gym.maps.polygon import _EPS, bounds, make_polygon

__all__ = ["FAMILIES", "TRAINING_FAMILIES", "drift_track", "generate_columns", "generate_map", "generate_rocks",
           "map_params"]

_DECIMALS = 3  # generated coordinates are rounded to millimetres so saved YAML stays readable
_GEN_RESOLUTION = 0.25  # grid of the generators' feasibility check [m]
_MAX_ATTEMPTS = 50


def _r(x: float) -> float:
    return round(float(x), _DECIMALS)


class _Route(NamedTuple):
    """What the obstacles are drawn around: the start, the goal, the map's current (None: the env's) and,
    under it, the track a vehicle heading for the goal drifts along (see :func:`drift_track`)."""

    start: Start
    goal: Goal
    current: Current | None
    track: np.ndarray | None


def _draw_route(rng: np.random.Generator, cfg: RouteParams) -> _Route:
    j = cfg.endpoint_jitter
    # Headings are whole tenths of a degree so that the YAML (in degrees) round-trips exactly.
    heading = math.radians(round(rng.uniform(-cfg.heading_jitter_deg, cfg.heading_jitter_deg), 1))
    start = Start(cfg.start[0], _r(cfg.start[1] + rng.uniform(-j, j)), heading)
    goal = Goal(cfg.goal[0], _r(cfg.goal[1] + rng.uniform(-j, j)), cfg.goal_radius)
    current = _draw_current(rng, cfg)
    track = drift_track(start, goal, current, cfg.track_speed) if isinstance(cfg, CurrentsParams) and current else None
    return _Route(start, goal, current, track)


def _line_y(start: Start, goal: Goal, x: Any) -> Any:
    return start.y + (goal.y - start.y) * (x - start.x) / (goal.x - start.x)


def _blob(rng: np.random.Generator, centre: Point, radius: float) -> tuple[Point, ...]:
    """Convex hull of 5–9 points at jittered, evenly spread angles around ``centre``.

    Angular gaps stay below 180°, so the hull contains ``centre``.
    """
    n = int(rng.integers(5, 10))
    # One call draws the angles' jitter, the turn and the radii: uniform(lo, hi) is lo + (hi - lo) * random().
    u = rng.random(2 * n + 1)
    return tuple(map(tuple, _blob_outline(centre[0], centre[1], radius, u, _EPS).tolist()))


@njit(cache=True)
def _blob_outline(cx, cy, radius, u, eps):  # pragma: no cover - compiled
    """The blob's points from its ``2n + 1`` uniforms ``u``, then their strictly convex hull, CCW from the
    lowest-x vertex; compiled, since in Python the blobs are the costliest part of a map's generation.

    Points are rounded to millimetres as numpy's ``round`` does it, ``rint(x * 1000) / 1000``, which
    differs from ``round(x, 3)`` at some halves, keeping the sign of a zero. Given by angle around a point
    inside their hull, they need no sort for Graham's scan. The kernel calls no other module's, so numba's
    own check of this file keeps its cache right (see :mod:`sparus_gym.jit`).
    """
    n = (u.shape[0] - 1) // 2
    step, turn = 2 * math.pi / n, (2 * math.pi - 0.0) * u[n]
    points = np.empty((n, 2))
    first = 0  # the lexicographic minimum: a hull vertex
    for k in range(n):
        angle = (k + (-0.3 + (0.3 - -0.3) * u[k])) * step + turn
        r = radius * (0.6 + (1.0 - 0.6) * u[n + 1 + k])
        x, y = (cx + r * math.cos(angle)) * 1e3, (cy + r * math.sin(angle)) * 1e3
        points[k, 0], points[k, 1] = math.copysign(np.rint(x), x) / 1e3, math.copysign(np.rint(y), y) / 1e3
        if points[k, 0] < points[first, 0] or (points[k, 0] == points[first, 0] and points[k, 1] < points[first, 1]):
            first = k
    hull = np.empty((n + 1, 2))
    m = 0
    for q in range(n + 1):  # round to the first again, to close
        x, y = points[(first + q) % n, 0], points[(first + q) % n, 1]
        while m >= 2 and ((hull[m - 1, 0] - hull[m - 2, 0]) * (y - hull[m - 2, 1])
                          - (hull[m - 1, 1] - hull[m - 2, 1]) * (x - hull[m - 2, 0])) <= eps:
            m -= 1
        hull[m, 0], hull[m, 1] = x, y
        m += 1
    return hull[: m - 1]


_BLOB_OFFSET = (0.4, 0.9)  # extra blobs' centres, as a fraction of the way to a vertex of the first
_BLOB_SCALE = (0.5, 0.8)  # extra blobs' radii relative to the first


def _rock(rng: np.random.Generator, centre: Point, size: float, height: float) -> list[Polygon]:
    """1–3 overlapping convex blobs inside the disc of diameter ``size`` around ``centre``."""
    n_blobs = int(rng.integers(1, 4))
    reach = 1.0 if n_blobs == 1 else _BLOB_OFFSET[1] + _BLOB_SCALE[1]
    radius = size / 2 / reach
    first = _blob(rng, centre, radius)
    blobs = [first]
    cx, cy = centre
    for _ in range(n_blobs - 1):
        # A centre between the first blob's centre and one of its vertices lies inside it: they overlap.
        vx, vy = first[int(rng.integers(len(first)))]
        t = rng.uniform(*_BLOB_OFFSET)
        inner = (cx + t * (vx - cx), cy + t * (vy - cy))
        blobs.append(_blob(rng, inner, radius * rng.uniform(*_BLOB_SCALE)))
    # A strictly convex CCW hull is already what make_polygon would return; skipping its validation
    # makes a rocks map several times cheaper to generate, which every training reset pays.
    return [Polygon(b, float(height), (b,)) for b in blobs]


def _rock_heights(rng: np.random.Generator, cfg: RocksParams, n: int) -> np.ndarray:
    keel = cfg.altitude - cfg.hull_radius
    h0, h1 = cfg.rock_height
    low = np.zeros(n, dtype=bool)
    low[rng.permutation(n)[: round(cfg.low_fraction * n)]] = True
    # Both heights are drawn for every rock so the draws do not depend on which rocks are low; max()
    # keeps the unused range valid when low_fraction is 0.
    low_h = rng.uniform(h0, max(h0, keel - HEIGHT_MARGIN), n)
    high_h = rng.uniform(max(h0, keel + HEIGHT_MARGIN), h1, n)
    return np.round(np.where(low, low_h, high_h), _DECIMALS)


def _draw_rocks(rng: np.random.Generator, cfg: RocksParams, route: _Route,
                lines: Sequence[Callable[[np.ndarray], np.ndarray]] = ()) -> tuple[Obstacle, ...]:
    """Rocks across the band, ``line_fraction`` of them near the route's lines (``y`` of ``x``; the
    straight start→goal line if none), taken in turn."""
    start, goal = route.start, route.goal
    ys_of: Sequence[Callable[[np.ndarray], np.ndarray]] = lines or [functools.partial(_line_y, start, goal)]
    h = cfg.size[1]
    b0, b1 = cfg.band
    n = max(1, round(cfg.density * (b1 - b0) * h / 1000.0))
    n_line = round(cfg.line_fraction * n)
    xs = rng.uniform(b0, b1, n)
    ys = rng.uniform(0.0, h, n)
    on_line = np.empty(n_line)
    for k, line in enumerate(ys_of):
        on_line[k :: len(ys_of)] = line(xs[:n_line][k :: len(ys_of)])
    ys[:n_line] = on_line + rng.uniform(-cfg.line_width, cfg.line_width, n_line)
    centres = np.round(np.column_stack([xs, np.clip(ys, 0.0, h)]), _DECIMALS)
    sizes = rng.uniform(*cfg.rock_size, n)
    heights = _rock_heights(rng, cfg, n)
    obstacles: list[Obstacle] = []
    # Python floats from here on: the same arithmetic as on numpy scalars, without their overhead.
    for (cx, cy), size, height in zip(centres.tolist(), sizes.tolist(), heights.tolist(), strict=True):
        near = min(math.hypot(cx - start.x, cy - start.y), math.hypot(cx - goal.x, cy - goal.y))
        # Dropped, not redrawn: the default band never reaches the keep-out discs.
        if near < cfg.keep_out + size / 2:
            continue
        obstacles.extend(_rock(rng, (cx, cy), size, height))
    return tuple(obstacles)


def _count(rng: np.random.Generator, bounds: tuple[float, float]) -> int:
    """A whole number drawn uniformly from the inclusive range ``bounds``."""
    return int(rng.integers(round(bounds[0]), round(bounds[1]) + 1))


def _along(rng: np.random.Generator, centre: Point, direction: Point, extent: tuple[float, float],
           diameter: tuple[float, float], gap: tuple[float, float], jitter: float, height: float,
           openings: Sequence[tuple[float, float]] = ()) -> list[Circle]:
    """Columns along the line through ``centre`` in unit ``direction``, their centres from ``extent[0]``
    to ``extent[1]`` (arc length along the line), neighbours' surfaces ``gap`` apart, nothing across
    each opening ``(start, end)`` (arc lengths, in order). Centres move up to ± ``jitter`` across the
    line, which only widens the gaps."""
    (cx, cy), (dx, dy) = centre, direction
    pending = list(openings)
    columns: list[Circle] = []
    s, r = extent[0], rng.uniform(*diameter) / 2
    while pending and s + r > pending[0][0]:  # the first column would stand in an opening
        s = pending.pop(0)[1] + r
    while s <= extent[1]:
        off = rng.uniform(-jitter, jitter)
        columns.append(Circle(_r(cx + s * dx + off * dy), _r(cy + s * dy - off * dx), _r(r), height))
        r_next = rng.uniform(*diameter) / 2
        # 2 mm pay for rounding the centres and radii.
        s_next = s + r + rng.uniform(*gap) + r_next + 2e-3
        while pending and s_next + r_next > pending[0][0]:  # the next column reaches into an opening
            s_next = max(s_next, pending.pop(0)[1] + r_next + 2e-3)
        s, r = s_next, r_next
    return columns


def _draw_columns(rng: np.random.Generator, cfg: ColumnsParams, route: _Route) -> tuple[Obstacle, ...]:
    start, goal = route.start, route.goal
    w, h = cfg.size
    rows = _count(rng, cfg.rows)
    spacing = rng.uniform(*cfg.row_spacing)
    angle = math.radians(rng.uniform(*cfg.row_angle))
    direction = (math.sin(angle), math.cos(angle))  # along a row: +y when the row is square to the route
    columns: list[Obstacle] = []
    previous: list[float] = []  # y of the last row's openings
    for k in range(rows):
        x = cfg.row_x + (k - (rows - 1) / 2) * spacing
        centre = (x, _line_y(start, goal, x))
        # Arc lengths where the row crosses y = 0 and y = h, one column beyond.
        lo = (-cfg.diameter[1] - centre[1]) / direction[1]
        hi = (h + cfg.diameter[1] - centre[1]) / direction[1]
        for _ in range(_MAX_ATTEMPTS):  # openings anywhere inside the map, staggered from the last row's
            widths = rng.uniform(*cfg.opening_width, _count(rng, cfg.openings))
            middles = rng.uniform(-centre[1] / direction[1], (h - centre[1]) / direction[1], len(widths))
            spans = sorted(zip((middles - widths / 2).tolist(), (middles + widths / 2).tolist(), strict=True))
            ys = [centre[1] + 0.5 * (a + b) * direction[1] for a, b in spans]
            # Openings of a row keep room for a column between them, so two never merge into one.
            room = 2 * cfg.diameter[1] + cfg.gap[1]
            apart = all(a1 > b0 + room for (_, b0), (a1, _) in itertools.pairwise(spans))
            if apart and all(abs(y - p) >= cfg.stagger for y in ys for p in previous):
                break
        previous = ys
        row = _along(rng, centre, direction, (lo, hi), cfg.diameter, cfg.gap, cfg.column_jitter,
                     cfg.column_height, spans)
        columns.extend(c for c in row if -c.radius < c.y < h + c.radius and 0 < c.x < w)
    return tuple(columns)


def _unit(a: Point, b: Point) -> tuple[float, Point]:
    """The length of ``a``→``b`` and its unit direction."""
    length = math.dist(a, b)
    return length, ((b[0] - a[0]) / length, (b[1] - a[1]) / length)


def _rubble(rng: np.random.Generator, a: Point, b: Point, size: tuple[float, float], height: float
            ) -> list[Obstacle]:
    """Overlapping rock blobs of diameters ``size`` from ``a`` to ``b``."""
    length, direction = _unit(a, b)
    blobs: list[Obstacle] = []
    s = 0.0
    while s <= length:
        diameter = rng.uniform(*size)
        hull = _blob(rng, (a[0] + s * direction[0], a[1] + s * direction[1]), diameter / 2)
        blobs.append(Polygon(hull, height, (hull,)))
        s += 0.35 * diameter  # a blob's radius is at least 0.6 of diameter / 2: neighbours overlap
    return blobs


def _wall(rng: np.random.Generator, a: Point, b: Point, cfg: TrapsParams, columns: bool, height: float
          ) -> list[Obstacle]:
    """A wall from ``a`` to ``b``: columns too close for the hull, or overlapping rock blobs."""
    if columns:
        length, direction = _unit(a, b)
        return list(_along(rng, a, direction, (0.0, length), cfg.wall_size, cfg.wall_gap, 0.0, height))
    return _rubble(rng, a, b, cfg.wall_size, height)


#: Each formation's walls in its own frame, mouth facing -x: depth d, mouth width w.
_FORMATIONS: dict[str, Callable[[float, float], list[tuple[Point, Point]]]] = {
    "U": lambda d, w: [((0.0, -w / 2), (d, -w / 2)), ((d, -w / 2), (d, w / 2)), ((d, w / 2), (0.0, w / 2))],
    "L": lambda d, w: [((d, -w / 2), (d, w / 2)), ((d, w / 2), (0.0, w / 2))],
    "V": lambda d, w: [((0.0, -w / 2), (d, 0.0)), ((d, 0.0), (0.0, w / 2))],
}


def _draw_traps(rng: np.random.Generator, cfg: TrapsParams, route: _Route) -> tuple[Obstacle, ...]:
    start, goal = route.start, route.goal
    h = cfg.size[1]
    b0, b1 = cfg.band
    placed: list[Point] = []
    obstacles: list[Obstacle] = []
    for k in range(_count(rng, cfg.traps)):
        kind = "ULV"[int(rng.integers(3))]
        width = rng.uniform(*cfg.width)
        depth = rng.uniform(cfg.depth[0], min(cfg.depth[1], cfg.depth_ratio * width))
        facing = rng.random() < cfg.facing_start
        for _ in range(_MAX_ATTEMPTS):
            # The first formation's mouth on the straight route: its back blocks the line.
            x = rng.uniform(b0, b1 - depth)
            y = _line_y(start, goal, x) if k == 0 else rng.uniform(0.0, h)
            if all(math.dist((x, y), p) >= cfg.spread for p in placed):
                break
        placed.append((x, y))
        towards = math.atan2(y - start.y, x - start.x)  # local +x away from the start: the mouth faces it
        heading = towards + math.radians(rng.uniform(-30.0, 30.0)) if facing else rng.uniform(-math.pi, math.pi)
        c, s = math.cos(heading), math.sin(heading)
        columns = rng.random() < cfg.column_walls
        height = rng.uniform(*cfg.wall_height)
        for (ax, ay), (bx, by) in _FORMATIONS[kind](depth, width):
            a, b = (x + c * ax - s * ay, y + s * ax + c * ay), (x + c * bx - s * by, y + s * bx + c * by)
            obstacles.extend(_wall(rng, a, b, cfg, columns, height))
    rocks = _draw_rocks(rng, cfg, route)
    keep = [o for o in obstacles if _clear_of_route(o, start, goal, cfg.keep_out)]
    return (*keep, *rocks)


def _clear_of_route(o: Obstacle, start: Start, goal: Goal, keep_out: float) -> bool:
    """Whether ``o``'s bounding box keeps ``keep_out`` from the start and the goal."""
    x0, y0, x1, y1 = bounds(o)
    for p in (start, goal):
        dx, dy = max(x0 - p.x, 0.0, p.x - x1), max(y0 - p.y, 0.0, p.y - y1)
        if math.hypot(dx, dy) < keep_out:
            return False
    return True


def drift_track(start: Start, goal: Goal, current: Current, speed: float, step: float = 0.5) -> np.ndarray:
    """Ground track [m] (k, 2) of a vehicle that keeps pointing at the goal under ``current``, from the
    start into the goal circle: its controller holds ``speed`` [m/s] over ground along the heading, and
    nothing holds its sway, so across the heading it moves with the current (a pursuit curve). The
    track stops where it no longer gains ground towards the goal."""
    cx, cy = current.speed * math.cos(current.direction), current.speed * math.sin(current.direction)
    x, y = start.x, start.y
    points = [(x, y)]
    dt = step / speed
    for _ in range(math.ceil(3 * math.hypot(goal.x - x, goal.y - y) / step)):
        dx, dy = goal.x - x, goal.y - y
        distance = math.hypot(dx, dy)
        if distance <= goal.radius:
            break
        hx, hy = dx / distance, dy / distance
        across = -hy * cx + hx * cy  # the current's component to port of the heading
        x, y = x + (speed * hx - across * hy) * dt, y + (speed * hy + across * hx) * dt
        if x <= points[-1][0]:
            break
        points.append((x, y))
    return np.array(points)


def _draw_currents(rng: np.random.Generator, cfg: CurrentsParams, route: _Route) -> tuple[Obstacle, ...]:
    start, goal, track = route.start, route.goal, route.track
    assert track is not None
    # Half of the line rocks block the straight line, half the track a vehicle heading for the goal drifts along.
    lines = [functools.partial(_line_y, start, goal), functools.partial(np.interp, xp=track[:, 0], fp=track[:, 1])]
    h = cfg.size[1]
    b0, b1 = cfg.band
    n = round(cfg.pile_density * (b1 - b0) * h / 1000.0)
    xs, ys = rng.uniform(b0, b1, n), rng.uniform(0.0, h, n)
    radii = rng.uniform(*cfg.pile_diameter, n) / 2
    piles = [Circle(_r(x), _r(y), _r(r), cfg.pile_height) for x, y, r in zip(xs.tolist(), ys.tolist(), radii.tolist(),
                                                                         strict=True)]
    return (*_draw_rocks(rng, cfg, route, lines), *(p for p in piles if _clear_of_route(p, start, goal, cfg.keep_out)))


def _draw_clutter(rng: np.random.Generator, cfg: ClutterParams, route: _Route) -> tuple[Obstacle, ...]:
    start, goal = route.start, route.goal
    h = cfg.size[1]
    b0, b1 = cfg.band
    n = round(rng.uniform(*cfg.density) * (b1 - b0) * h / 1000.0)
    # Two discs too close lie less than the widest rock plus the passage apart, so in the same or
    # adjacent cells of that size: only those are tested, with the same arithmetic as testing all.
    reach = cfg.rock_size[1] + cfg.passage
    cells: dict[tuple[int, int], list[tuple[float, float, float]]] = {}
    placed = 0
    obstacles: list[Obstacle] = []
    for _ in range(30 * n):  # candidates; a dense field runs out of room before the density is met
        if placed == n:
            break
        cx, cy, size = _r(rng.uniform(b0, b1)), _r(rng.uniform(0.0, h)), rng.uniform(*cfg.rock_size)
        r = size / 2
        near = min(math.hypot(cx - start.x, cy - start.y), math.hypot(cx - goal.x, cy - goal.y))
        ci, cj = math.floor(cx / reach), math.floor(cy / reach)
        if near < cfg.keep_out + r or any(
            math.hypot(cx - x, cy - y) < r + q + cfg.passage
            for di in (-1, 0, 1) for dj in (-1, 0, 1) for x, y, q in cells.get((ci + di, cj + dj), ())
        ):
            continue
        cells.setdefault((ci, cj), []).append((cx, cy, r))
        placed += 1
        obstacles.extend(_rock(rng, (cx, cy), size, _r(rng.uniform(*cfg.rock_height))))
    return tuple(obstacles)


def _slab(a: Point, b: Point, thickness: float, height: float) -> Polygon:
    """A solid wall of ``thickness`` from ``a`` to ``b``: a rectangle."""
    _, (dx, dy) = _unit(a, b)
    nx, ny = -dy * thickness / 2, dx * thickness / 2
    corners = [(a[0] - nx, a[1] - ny), (b[0] - nx, b[1] - ny), (b[0] + nx, b[1] + ny), (a[0] + nx, a[1] + ny)]
    return make_polygon([(_r(x), _r(y)) for x, y in corners], height)


def _composed_wall(rng: np.random.Generator, cfg: ComposedParams, centre: Point, angle: float) -> list[Obstacle]:
    """A polyline of ``wall_segments`` slabs or rubble walls, ``length`` end to end along it, centred on
    ``centre``; at ``angle`` 0 its first segment runs along +y."""
    n = _count(rng, cfg.wall_segments)
    step = rng.uniform(*cfg.length) / n
    solid = rng.random() < cfg.solid_walls
    height = _r(rng.uniform(*cfg.height))
    heading = math.pi / 2 - angle
    points = [(0.0, 0.0)]
    for k in range(n):
        if k:
            heading += math.radians(rng.uniform(*cfg.wall_turn)) * (1.0 if rng.random() < 0.5 else -1.0)
        points.append((points[-1][0] + step * math.cos(heading), points[-1][1] + step * math.sin(heading)))
    # The bounding box's middle on the centre, so that a bent wall straddles it as a straight one does.
    xs, ys = [x for x, _ in points], [y for _, y in points]
    dx, dy = centre[0] - (min(xs) + max(xs)) / 2, centre[1] - (min(ys) + max(ys)) / 2
    corners = [(x + dx, y + dy) for x, y in points]
    walls: list[Obstacle] = []
    for a, b in itertools.pairwise(corners):
        if solid:
            walls.append(_slab(a, b, rng.uniform(*cfg.wall_size), height))
        else:
            walls.extend(_rubble(rng, a, b, cfg.wall_size, height))
    return walls


def _composed_piles(rng: np.random.Generator, cfg: ComposedParams, centre: Point, angle: float) -> list[Obstacle]:
    """A row of piles ``length`` long through ``centre``, one ``pile_gap`` apart, with ``openings``."""
    half = rng.uniform(*cfg.length) / 2
    gap = rng.uniform(*cfg.pile_gap)
    widths = rng.uniform(*cfg.opening_width, _count(rng, cfg.openings))
    middles = rng.uniform(-half, half, len(widths))
    spans = sorted(zip((middles - widths / 2).tolist(), (middles + widths / 2).tolist(), strict=True))
    direction = (math.sin(angle), math.cos(angle))
    height = _r(rng.uniform(*cfg.height))
    return list(_along(rng, centre, direction, (-half, half), cfg.pile_diameter, (gap, gap), cfg.pile_jitter,
                       height, spans))


def _composed_rocks(rng: np.random.Generator, cfg: ComposedParams, centre: Point, angle: float) -> list[Obstacle]:
    """``cluster_rocks`` rocks spread evenly over an ellipse around ``centre``, long along ``angle``."""
    n = _count(rng, cfg.cluster_rocks)
    half_length = rng.uniform(*cfg.cluster_radius)
    half_width = half_length * rng.uniform(*cfg.cluster_aspect)
    r, t = np.sqrt(rng.random(n)), rng.uniform(0.0, 2 * math.pi, n)  # uniform over the unit disc
    u, v = half_length * r * np.cos(t), half_width * r * np.sin(t)
    (dx, dy), (cx, cy) = (math.sin(angle), math.cos(angle)), centre
    centres = np.round(np.column_stack([cx + u * dx + v * dy, cy + u * dy - v * dx]), _DECIMALS)
    sizes = rng.uniform(*cfg.rock_size, n)
    heights = _rock_heights(rng, cfg, n)
    rocks: list[Obstacle] = []
    for (x, y), size, height in zip(centres.tolist(), sizes.tolist(), heights.tolist(), strict=True):
        rocks.extend(_rock(rng, (x, y), size, height))
    return rocks


#: The composed family's elements, in the order of ``ComposedParams.kind_weights``.
_ELEMENTS: dict[str, Callable[[np.random.Generator, ComposedParams, Point, float], list[Obstacle]]] = {
    "wall": _composed_wall,
    "piles": _composed_piles,
    "rocks": _composed_rocks,
}


def _draw_composed(rng: np.random.Generator, cfg: ComposedParams, route: _Route) -> tuple[Obstacle, ...]:
    start, goal = route.start, route.goal
    b0, b1 = cfg.band
    shares = np.array(cfg.kind_weights) / sum(cfg.kind_weights)
    kinds = list(_ELEMENTS.values())
    obstacles: list[Obstacle] = []
    for k in range(_count(rng, cfg.elements)):
        make = kinds[int(rng.choice(len(kinds), p=shares))]
        x = rng.uniform(b0, b1)
        # The first element on the straight route, which it most often blocks; the others anywhere near it.
        y = _line_y(start, goal, x) + (0.0 if k == 0 else rng.uniform(-cfg.offset, cfg.offset))
        obstacles.extend(make(rng, cfg, (x, y), math.radians(rng.uniform(*cfg.angle))))
    keep = [o for o in obstacles if _clear_of_route(o, start, goal, cfg.keep_out)]
    return (*keep, *_draw_rocks(rng, cfg, route))


def _draw_current(rng: np.random.Generator, cfg: RouteParams) -> Current | None:
    """The map's current: drawn for the currents family and for ``current_fraction`` of the composed
    maps, none for the others (the env then sets it)."""
    if isinstance(cfg, ComposedParams):
        if rng.random() >= cfg.current_fraction:
            return None
    elif not isinstance(cfg, CurrentsParams):
        return None
    # Whole tenths of a degree, so that the YAML (in degrees) round-trips exactly.
    return Current(_r(rng.uniform(*cfg.current_speed)), math.radians(round(rng.uniform(0.0, 360.0), 1)))


def _check_seed(seed: int) -> None:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")


def _generate(family: str, seed: int, cfg: RouteParams, draw: Callable[..., tuple[Obstacle, ...]]) -> Map:
    _check_seed(seed)
    rng = np.random.default_rng(seed)
    for _ in range(_MAX_ATTEMPTS):
        route = _draw_route(rng, cfg)
        m = Map(f"{family}-{seed}", cfg.size, cfg.altitude, route.start, route.goal, draw(rng, cfg, route),
                route.current)
        blocked = blocked_cells(m, cfg.clearance, _GEN_RESOLUTION, cfg.hull_radius)
        # A map whose straight route is open would test nothing; under a current, nor one where heading for
        # the goal drifts the vehicle round the obstacles.
        open_track = route.track is not None and not line_blocked(m, blocked, _GEN_RESOLUTION, route.track)
        if connected(m, ~blocked, _GEN_RESOLUTION) and line_blocked(m, blocked, _GEN_RESOLUTION) and not open_track:
            return m
    raise RuntimeError(
        f"no feasible {family} map with a blocked straight route for seed {seed} in {_MAX_ATTEMPTS} draws"
    )


@functools.lru_cache(maxsize=256)
def _cached_map(family: str, seed: int, cfg: RouteParams) -> Map:
    """A generated map, kept for later calls: maps are frozen, so callers can share them.

    The key is the validated parameters, so spellings that mean the same (``[0.5, 1]`` and
    ``(0.5, 1.0)``) share an entry. A rocks map takes some 85 kB, so a full cache about 20 MB.
    """
    return _generate(family, seed, cfg, _FAMILIES[family][1])


def generate_rocks(seed: int, cfg: RocksParams | None = None) -> Map:
    """A field of rocks, reproducible from ``seed``.

    Layouts are redrawn from the same generator until the map is feasible
    (:func:`~sparus_gym.maps.is_feasible` with ``cfg.clearance`` and ``cfg.hull_radius``) and the
    straight start→goal line is blocked. Like :func:`generate_map`, this returns a cached map when it
    has made the same one before.

    Raises:
        RuntimeError: No acceptable map in 50 draws.
    """
    _check_seed(seed)
    return _cached_map("rocks", seed, cfg or RocksParams())


def generate_columns(seed: int, cfg: ColumnsParams | None = None) -> Map:
    """A breakwater of columns, reproducible from ``seed``; redrawn like :func:`generate_rocks`."""
    _check_seed(seed)
    return _cached_map("columns", seed, cfg or ColumnsParams())


_FAMILIES: dict[str, tuple[type[RouteParams], Callable[..., tuple[Obstacle, ...]]]] = {
    "rocks": (RocksParams, _draw_rocks),
    "columns": (ColumnsParams, _draw_columns),
    "traps": (TrapsParams, _draw_traps),
    "currents": (CurrentsParams, _draw_currents),
    "clutter": (ClutterParams, _draw_clutter),
    "decoys": (DecoysParams, _draw_rocks),
    "composed": (ComposedParams, _draw_composed),
}
#: Generated families for training only: no evaluation or validation suite of the benchmark draws them,
#: nor ``map="random"`` unless ``map_weights`` names them.
TRAINING_FAMILIES = ("composed",)
#: Generated map families of the benchmark: ``map="random"`` draws among them.
FAMILIES = tuple(f for f in _FAMILIES if f not in TRAINING_FAMILIES)


def map_params(family: str, params: dict[str, Any], hull_radius: float = HULL_RADIUS) -> RouteParams:
    """Validated generator parameters of ``family`` for a vehicle of ``hull_radius`` [m].

    Unknown families and keys raise ``ValueError``; the hull radius is the vehicle's, not a key of ``params``.
    """
    if family not in _FAMILIES:
        raise ValueError(f"unknown map family {family!r} (valid families: {', '.join(_FAMILIES)})")
    cls = _FAMILIES[family][0]
    valid = [f.name for f in dataclasses.fields(cls) if f.name != "hull_radius"]
    check_keys(params, valid, what=f"{family} parameter")
    return cls(**params, hull_radius=hull_radius)


def generate_map(family: str, seed: int, *, hull_radius: float = HULL_RADIUS, **params: Any) -> Map:
    """A generated map of ``family`` (one of :data:`FAMILIES` or :data:`TRAINING_FAMILIES`) with generator
    parameters ``params``.

    ``hull_radius`` [m] is the vehicle's: it decides which obstacles are collidable, in the
    feasibility check and in the drawing of rock heights. The last 256 maps made are cached, keyed by
    family, seed and the validated parameters, so generating a map again (an evaluation suite, say)
    returns the very same object at once.

    Raises:
        ValueError: Unknown family, unknown or impossible parameter, bad seed.
        RuntimeError: No acceptable map in 50 draws.
    """
    cfg = map_params(family, params, hull_radius)
    # Before the cache: True == 1 and 1.0 == 1 as keys, but they are not seeds.
    _check_seed(seed)
    return _cached_map(family, seed, cfg)
