"""Map generators: the route, rocks and columns drawn from a seed, redrawn until feasible, and cached."""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..validation import check_keys
from .grid import blocked_cells
from .model import HULL_RADIUS, Circle, Goal, Map, Obstacle, Point, Polygon, Start
from .params import HEIGHT_MARGIN, ColumnsParams, RocksParams, RouteParams
from .paths import connected, line_blocked
from .polygon import convex_hull

__all__ = ["FAMILIES", "generate_columns", "generate_map", "generate_rocks", "map_params"]

_DECIMALS = 3  # generated coordinates are rounded to millimetres so saved YAML stays readable
_GEN_RESOLUTION = 0.25  # grid of the generators' feasibility check [m]
_MAX_ATTEMPTS = 50


def _r(x: float) -> float:
    return round(float(x), _DECIMALS)


def _draw_route(rng: np.random.Generator, cfg: RouteParams) -> tuple[Start, Goal]:
    j = cfg.endpoint_jitter
    # Headings are whole tenths of a degree so that the YAML (in degrees) round-trips exactly.
    heading = math.radians(round(rng.uniform(-cfg.heading_jitter_deg, cfg.heading_jitter_deg), 1))
    start = Start(cfg.start[0], _r(cfg.start[1] + rng.uniform(-j, j)), heading)
    return start, Goal(cfg.goal[0], _r(cfg.goal[1] + rng.uniform(-j, j)), cfg.goal_radius)


def _line_y(start: Start, goal: Goal, x: Any) -> Any:
    return start.y + (goal.y - start.y) * (x - start.x) / (goal.x - start.x)


def _blob(rng: np.random.Generator, centre: Point, radius: float) -> list[Point]:
    """Convex hull of 5–9 points at jittered, evenly spread angles around ``centre``.

    Angular gaps stay below 180°, so the hull contains ``centre``.
    """
    n = int(rng.integers(5, 10))
    angles = (np.arange(n) + rng.uniform(-0.3, 0.3, n)) * (2 * np.pi / n) + rng.uniform(0, 2 * np.pi)
    radii = radius * rng.uniform(0.6, 1.0, n)
    xs = (centre[0] + radii * np.cos(angles)).round(_DECIMALS).tolist()
    ys = (centre[1] + radii * np.sin(angles)).round(_DECIMALS).tolist()
    return convex_hull(zip(xs, ys, strict=True))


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
    return [Polygon(tuple(b), float(height), (tuple(b),)) for b in blobs]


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


def _draw_rocks(rng: np.random.Generator, cfg: RocksParams, start: Start, goal: Goal) -> tuple[Obstacle, ...]:
    h = cfg.size[1]
    b0, b1 = cfg.band
    n = max(1, round(cfg.density * (b1 - b0) * h / 1000.0))
    n_line = round(cfg.line_fraction * n)
    xs = rng.uniform(b0, b1, n)
    ys = rng.uniform(0.0, h, n)
    ys[:n_line] = _line_y(start, goal, xs[:n_line]) + rng.uniform(-cfg.line_width, cfg.line_width, n_line)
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


def _column_row(rng: np.random.Generator, cfg: ColumnsParams, x: float, y0: float, r0: float) -> list[Circle]:
    """A row of columns grown both ways from one at ``y0`` until it crosses the map."""
    h, j = cfg.size[1], cfg.column_jitter
    y0, r0 = _r(y0), _r(r0)
    placed = [(y0, r0)]
    for direction in (1.0, -1.0):
        y, r = y0, r0
        while (y - r < h) if direction > 0 else (y + r > 0):
            r_next = _r(rng.uniform(*cfg.diameter) / 2)
            # The gap guarantee overrides the jittered spacing; 1 mm pays for rounding y.
            step = max(cfg.spacing + rng.uniform(-j, j), r + r_next + cfg.min_gap + 1e-3)
            y, r = _r(y + direction * step), r_next
            placed.append((y, r))
    return [Circle(_r(x + rng.uniform(-j, j)), y, r, cfg.column_height) for y, r in sorted(placed) if -r < y < h + r]


def _draw_columns(rng: np.random.Generator, cfg: ColumnsParams, start: Start, goal: Goal) -> tuple[Obstacle, ...]:
    columns: list[Obstacle] = []
    for k in range(cfg.rows):
        x = cfg.row_x + (k - (cfg.rows - 1) / 2) * cfg.row_spacing
        r0 = rng.uniform(*cfg.diameter) / 2
        # Even rows: a column across the straight line; odd rows: a gap there, half a spacing over.
        y0 = _line_y(start, goal, x) + (k % 2) * cfg.spacing / 2 + rng.uniform(-0.5, 0.5) * r0
        columns.extend(_column_row(rng, cfg, x, y0, r0))
    return tuple(columns)


def _check_seed(seed: int) -> None:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")


def _generate(family: str, seed: int, cfg: RouteParams, draw: Callable[..., tuple[Obstacle, ...]]) -> Map:
    _check_seed(seed)
    rng = np.random.default_rng(seed)
    for _ in range(_MAX_ATTEMPTS):
        start, goal = _draw_route(rng, cfg)
        m = Map(f"{family}-{seed}", cfg.size, cfg.altitude, start, goal, draw(rng, cfg, start, goal))
        blocked = blocked_cells(m, cfg.clearance, _GEN_RESOLUTION, cfg.hull_radius)
        # A map whose straight route is open would test nothing.
        if connected(m, ~blocked, _GEN_RESOLUTION) and line_blocked(m, blocked, _GEN_RESOLUTION):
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
}
#: Generated map families.
FAMILIES = tuple(_FAMILIES)


def map_params(family: str, params: dict[str, Any], hull_radius: float = HULL_RADIUS) -> RouteParams:
    """Validated generator parameters of ``family`` for a vehicle of ``hull_radius`` [m].

    Unknown families and keys raise ``ValueError``; the hull radius is the vehicle's, not a key of ``params``.
    """
    if family not in _FAMILIES:
        raise ValueError(f"unknown map family {family!r} (valid families: {', '.join(FAMILIES)})")
    cls = _FAMILIES[family][0]
    valid = [f.name for f in dataclasses.fields(cls) if f.name != "hull_radius"]
    check_keys(params, valid, what=f"{family} parameter")
    return cls(**params, hull_radius=hull_radius)


def generate_map(family: str, seed: int, *, hull_radius: float = HULL_RADIUS, **params: Any) -> Map:
    """A generated map of ``family`` ("rocks" or "columns") with generator parameters ``params``.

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
