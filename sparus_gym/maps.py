"""The world's true map: data model, YAML I/O, generators, rasterisation and path metrics.

Units are metres and seconds; angles are radians in memory and degrees in YAML files. The world
spans ``[0, w] x [0, h]`` over a flat seabed; the vehicle flies at the map's ``altitude`` and only
obstacles taller than its keel (``altitude - hull_radius``) are collidable, the rest pass beneath it.

Map seeds: the environment draws training map seeds from ``[0, 1_000_000_000)``
(:data:`TRAIN_SEED_RANGE`), the validation suites that pick the best model during training
(``rocks-val``, ``columns-val``) seeds in ``[1_000_000_000, 1_100_000_000)`` (:data:`VALIDATION_SEED_RANGE`),
and the evaluation suites seeds in ``[2_000_000_000, 2_100_000_000)`` (:data:`EVAL_SEED_RANGE`), so no
training episode ever sees a validation or evaluation map, and model selection never sees the test maps.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .resources import shipped_file, shipped_names

if TYPE_CHECKING:
    from importlib.abc import Traversable

__all__ = [
    "EVAL_SEED_RANGE",
    "FAMILIES",
    "HULL_RADIUS",
    "TRAIN_SEED_RANGE",
    "VALIDATION_SEED_RANGE",
    "VEHICLE_WIDTH",
    "Circle",
    "ColumnsParams",
    "Current",
    "Goal",
    "Map",
    "MapError",
    "Obstacle",
    "Polygon",
    "RocksParams",
    "RouteParams",
    "Start",
    "Suite",
    "clearance_grid",
    "generate_columns",
    "generate_map",
    "generate_rocks",
    "is_feasible",
    "load_map",
    "load_suite",
    "make_polygon",
    "map_from_dict",
    "map_params",
    "map_to_dict",
    "rasterize",
    "resolve_map",
    "save_map",
    "shipped_map",
    "shortest_path",
    "shortest_path_length",
]

#: Sparus II hull radius [m] (0.23 m diameter).
HULL_RADIUS = 0.115
#: Sparus II hull width [m].
VEHICLE_WIDTH = 2 * HULL_RADIUS
#: Map seeds the environment draws for training episodes, ``[low, high)``.
TRAIN_SEED_RANGE = (0, 1_000_000_000)
#: Map seeds reserved for validation suites (model selection during training), ``[low, high)``.
VALIDATION_SEED_RANGE = (1_000_000_000, 1_100_000_000)
#: Map seeds reserved for evaluation suites, ``[low, high)``.
EVAL_SEED_RANGE = (2_000_000_000, 2_100_000_000)

Point = tuple[float, float]

_EPS = 1e-9  # tolerance of orientation tests [m²]; maps are metre-scale
_DECIMALS = 3  # generated coordinates are rounded to millimetres so saved YAML stays readable
_GEN_RESOLUTION = 0.25  # grid of the generators' feasibility check [m]
_MAX_ATTEMPTS = 50
# Generated rock heights keep this far from the keel height, so that small depth changes of the
# vehicle do not flip whether a rock is collidable.
_HEIGHT_MARGIN = 0.25
_YAML_WIDTH = 10_000  # one obstacle per line in saved maps


class MapError(ValueError):
    """A map, suite or polygon is malformed; the message names the source and the problem."""


# -- data model ----------------------------------------------------------------------------------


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
    """A vertical prism over a simple polygon; build it with :func:`make_polygon`.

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


# -- polygon geometry ----------------------------------------------------------------------------


def _cross(o: Point, a: Point, b: Point) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _signed_area(points: Sequence[Point]) -> float:
    p = np.asarray(points, dtype=float)
    return 0.5 * float(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(np.roll(p[:, 0], -1), p[:, 1]))


def _is_convex(points: Sequence[Point]) -> bool:
    n = len(points)
    return all(_cross(points[k - 1], points[k], points[(k + 1) % n]) >= -_EPS for k in range(n))


def _orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Sign of the turn a→b→c per row: 1 left, -1 right, 0 collinear (within tolerance)."""
    d = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    return np.where(np.abs(d) <= _EPS, 0.0, np.sign(d))


def _within_box(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    lo, hi = np.minimum(a, b) - _EPS, np.maximum(a, b) + _EPS
    return np.all((lo <= c) & (c <= hi), axis=1)


def _segments_touch(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Whether closed segments ab and cd share a point, per row."""
    o1, o2, o3, o4 = _orient(a, b, c), _orient(a, b, d), _orient(c, d, a), _orient(c, d, b)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    touch = (
        ((o1 == 0) & _within_box(a, b, c))
        | ((o2 == 0) & _within_box(a, b, d))
        | ((o3 == 0) & _within_box(c, d, a))
        | ((o4 == 0) & _within_box(c, d, b))
    )
    return proper | touch


def _self_intersecting(p: np.ndarray) -> bool:
    n = len(p)
    prev, nxt = np.roll(p, 1, axis=0), np.roll(p, -1, axis=0)
    # Adjacent edges share a vertex by construction; they overlap only where the outline folds back.
    folds = (_orient(prev, p, nxt) == 0) & (np.einsum("ij,ij->i", prev - p, nxt - p) > 0)
    if folds.any():
        return True
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    return bool(np.any(_segments_touch(p[i], nxt[i], p[j], nxt[j])))


def _in_triangle(p: Point, a: Point, b: Point, c: Point) -> bool:
    return _cross(a, b, p) >= -_EPS and _cross(b, c, p) >= -_EPS and _cross(c, a, p) >= -_EPS


def _triangulate(pts: Sequence[Point]) -> list[list[int]]:
    """Ear clipping of a simple counter-clockwise polygon, as triangles of vertex indices."""
    n = len(pts)
    # Collinear vertices bound no area; dropping them keeps every ear non-degenerate.
    ring = [k for k in range(n) if abs(_cross(pts[k - 1], pts[k], pts[(k + 1) % n])) > _EPS]
    triangles: list[list[int]] = []
    while len(ring) > 3:
        for k in range(len(ring)):
            a, b, c = ring[k - 1], ring[k], ring[(k + 1) % len(ring)]
            turn = _cross(pts[a], pts[b], pts[c])
            if abs(turn) <= _EPS:  # clipping made this vertex flat
                del ring[k]
                break
            if turn > 0 and not any(_in_triangle(pts[v], pts[a], pts[b], pts[c]) for v in ring if v not in (a, b, c)):
                triangles.append([a, b, c])
                del ring[k]
                break
        else:  # only reachable through rounding trouble on nearly degenerate outlines
            raise MapError("polygon is too thin to split into convex parts")
    triangles.append(ring)
    return triangles


def _join(p: list[int], q: list[int], u: int, v: int) -> list[int]:
    """Union of parts ``p`` (with edge u→v) and ``q`` (with edge v→u) across their shared diagonal."""
    i, j = p.index(v), q.index(u)
    return p[i:] + p[:i] + (q[j:] + q[:j])[1:-1]


def _convex_parts(pts: Sequence[Point]) -> tuple[tuple[Point, ...], ...]:
    """Hertel–Mehlhorn: triangulate, then drop every diagonal whose removal leaves a convex part."""
    if _is_convex(pts):
        return (tuple(pts),)
    parts = dict(enumerate(_triangulate(pts)))
    owner = {(part[k - 1], part[k]): pid for pid, part in parts.items() for k in range(len(part))}
    diagonals = [(u, v) for u, v in owner if u < v and (v, u) in owner]
    for u, v in diagonals:
        p, q = owner[(u, v)], owner[(v, u)]
        merged = _join(parts[p], parts[q], u, v)
        if not _is_convex([pts[k] for k in merged]):
            continue
        parts[p] = merged
        del parts[q], owner[(u, v)], owner[(v, u)]
        owner.update({(merged[k - 1], merged[k]): p for k in range(len(merged))})
    return tuple(tuple(pts[k] for k in part) for part in parts.values())


def make_polygon(points: Iterable[Sequence[float]], height: float) -> Polygon:
    """Validate a simple polygon, orient it counter-clockwise and split it into convex parts.

    Args:
        points: Outline vertices, either orientation, without repeating the first at the end.
        height: Height above the seabed [m].

    Raises:
        MapError: Fewer than 3 points, a repeated point, zero area or a self-intersecting outline.
    """
    pts = [(float(x), float(y)) for x, y in points]
    if len(pts) < 3:
        raise MapError(f"polygon needs at least 3 points, got {len(pts)}")
    seen: set[Point] = set()
    for p in pts:
        if p in seen:
            raise MapError(f"polygon repeats the point {p}")
        seen.add(p)
    arr = np.asarray(pts)
    spread = np.linalg.svd(arr - arr.mean(axis=0), compute_uv=False)
    if spread[1] <= 1e-9 * spread[0]:
        raise MapError("polygon has zero area (its points are collinear)")
    if _self_intersecting(arr):
        raise MapError("polygon is self-intersecting")
    if _signed_area(pts) < 0:
        pts = [pts[0], *pts[:0:-1]]  # reverse, keeping the first vertex first
    return Polygon(tuple(pts), float(height), _convex_parts(pts))


def _convex_hull(points: Iterable[Point]) -> list[Point]:
    """Andrew's monotone chain: strictly convex hull, counter-clockwise."""
    pts = sorted(set(points))

    def chain(seq: Iterable[Point]) -> list[Point]:
        out: list[Point] = []
        for p in seq:
            while len(out) >= 2:
                (ox, oy), (ax, ay) = out[-2], out[-1]
                if (ax - ox) * (p[1] - oy) - (ay - oy) * (p[0] - ox) > _EPS:  # _cross, inlined: hot in generation
                    break
                out.pop()
            out.append(p)
        return out

    return chain(pts)[:-1] + chain(reversed(pts))[:-1]


def _bounds(obstacle: Obstacle) -> tuple[float, float, float, float]:
    """Axis-aligned bounding box ``(xmin, ymin, xmax, ymax)``."""
    if isinstance(obstacle, Circle):
        r = obstacle.radius
        return obstacle.x - r, obstacle.y - r, obstacle.x + r, obstacle.y + r
    xs, ys = zip(*obstacle.points, strict=True)
    return min(xs), min(ys), max(xs), max(ys)


def _convex_distance(x: float, y: float, part: Sequence[Point]) -> float:
    a = np.asarray(part)
    e = np.roll(a, -1, axis=0) - a
    w = np.array([x, y]) - a
    if np.all(e[:, 0] * w[:, 1] - e[:, 1] * w[:, 0] >= 0):
        return 0.0
    t = np.clip(np.einsum("ij,ij->i", w, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
    return float(np.min(np.hypot(*(w - t[:, None] * e).T)))


def _distance(x: float, y: float, obstacle: Obstacle) -> float:
    """Distance from a point to an obstacle, 0 inside it [m]."""
    if isinstance(obstacle, Circle):
        return max(0.0, math.hypot(x - obstacle.x, y - obstacle.y) - obstacle.radius)
    return min(_convex_distance(x, y, part) for part in obstacle.parts)


# -- YAML ----------------------------------------------------------------------------------------

_TOP_KEYS = (("name", "size", "altitude", "start", "goal"), ("description", "current", "obstacles"))
_SHAPE_KEYS = {"circle": ("shape", "x", "y", "radius", "height"), "polygon": ("shape", "points", "height")}


def _at(where: str, message: str) -> str:
    return f"{where}: {message}" if where else message


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _finite(value: Any) -> float | None:
    """The value as a float if it is a finite number (bools are not numbers), else None."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    try:
        x = float(value)
    except OverflowError:
        return None
    return x if math.isfinite(x) else None


def _check_keys(d: Any, required: Sequence[str], optional: Sequence[str], where: str) -> None:
    if not isinstance(d, dict):
        raise MapError(_at(where, f"expected a mapping, got {_show(d)}"))
    valid = (*required, *optional)
    for key in d:
        if key not in valid:
            raise MapError(_at(where, f"unknown key {key!r} (valid keys: {', '.join(valid)})"))
    for key in required:
        if key not in d:
            raise MapError(_at(where, f"missing key {key!r}"))


def _number(d: dict[str, Any], key: str, where: str, *, minimum: float | None = None, strict: bool = False) -> float:
    x = _finite(d[key])
    if x is None:
        raise MapError(_at(where, f"'{key}' must be a finite number, got {_show(d[key])}"))
    if minimum is not None and (x <= minimum if strict else x < minimum):
        raise MapError(_at(where, f"'{key}' must be {'>' if strict else '>='} {minimum:g}, got {x:g}"))
    return x


def _pair(value: Any) -> Point | None:
    if not isinstance(value, list | tuple) or len(value) != 2:
        return None
    x, y = _finite(value[0]), _finite(value[1])
    return None if x is None or y is None else (x, y)


def _parse_size(value: Any) -> tuple[float, float]:
    size = _pair(value)
    if size is None or min(size) <= 0:
        raise MapError(f"'size' must be a list of two positive numbers, got {_show(value)}")
    return size


def _parse_obstacle(d: Any, where: str) -> Obstacle:
    if not isinstance(d, dict):
        raise MapError(_at(where, f"expected a mapping, got {_show(d)}"))
    if "shape" not in d:
        raise MapError(_at(where, "missing key 'shape'"))
    shape = d["shape"]
    if shape not in _SHAPE_KEYS:
        raise MapError(_at(where, f"unknown shape {_show(shape)} (valid shapes: {', '.join(_SHAPE_KEYS)})"))
    _check_keys(d, _SHAPE_KEYS[shape], (), where)
    height = _number(d, "height", where, minimum=0.0, strict=True)
    if shape == "circle":
        radius = _number(d, "radius", where, minimum=0.0, strict=True)
        return Circle(_number(d, "x", where), _number(d, "y", where), radius, height)
    raw = d["points"]
    points = [p for p in map(_pair, raw) if p is not None] if isinstance(raw, list) else []
    if not isinstance(raw, list) or len(points) != len(raw):
        raise MapError(_at(where, f"'points' must be a list of [x, y] pairs of finite numbers, got {_show(raw)}"))
    try:
        return make_polygon(points, height)
    except MapError as exc:
        raise MapError(_at(where, str(exc))) from None


def _parse_map(d: Any) -> Map:
    _check_keys(d, *_TOP_KEYS, "")
    name, description = d["name"], d.get("description", "")
    if not isinstance(name, str) or not name.strip():
        raise MapError(f"'name' must be a non-empty string, got {_show(name)}")
    if not isinstance(description, str):
        raise MapError(f"'description' must be a string, got {_show(description)}")
    start, goal, current = d["start"], d["goal"], d.get("current")
    _check_keys(start, ("x", "y", "heading"), (), "start")
    _check_keys(goal, ("x", "y", "radius"), (), "goal")
    if current is not None:
        _check_keys(current, ("speed", "direction"), (), "current")
        current = Current(
            _number(current, "speed", "current", minimum=0.0),
            math.radians(_number(current, "direction", "current")),
        )
    obstacles = d.get("obstacles") or []
    if not isinstance(obstacles, list):
        raise MapError(f"'obstacles' must be a list, got {_show(obstacles)}")
    return Map(
        name=name,
        size=_parse_size(d["size"]),
        altitude=_number(d, "altitude", "", minimum=0.0, strict=True),
        start=Start(
            _number(start, "x", "start"),
            _number(start, "y", "start"),
            math.radians(_number(start, "heading", "start")),
        ),
        goal=Goal(
            _number(goal, "x", "goal"),
            _number(goal, "y", "goal"),
            _number(goal, "radius", "goal", minimum=0.0, strict=True),
        ),
        obstacles=tuple(_parse_obstacle(o, f"obstacles[{k}]") for k, o in enumerate(obstacles)),
        current=current,
        description=description,
    )


def _check_layout(m: Map) -> None:
    """Reject a route that starts or ends off the map or inside a collidable obstacle."""
    w, h = m.size
    s, g = m.start, m.goal
    if not (0 < s.x < w and 0 < s.y < h):
        raise MapError(f"start ({s.x:g}, {s.y:g}) lies outside the map [0, {w:g}] x [0, {h:g}]")
    if not (0 <= g.x <= w and 0 <= g.y <= h):
        raise MapError(f"goal ({g.x:g}, {g.y:g}) lies outside the map [0, {w:g}] x [0, {h:g}]")
    for k, obstacle in enumerate(m.obstacles):
        xmin, ymin, xmax, ymax = _bounds(obstacle)
        if xmax < 0 or ymax < 0 or xmin > w or ymin > h:
            raise MapError(f"obstacles[{k}]: lies entirely outside the map [0, {w:g}] x [0, {h:g}]")
        if not m.collidable(obstacle):
            continue
        if _distance(s.x, s.y, obstacle) < HULL_RADIUS:
            raise MapError(f"start ({s.x:g}, {s.y:g}) is inside (or within the hull radius of) obstacles[{k}]")
        if _distance(g.x, g.y, obstacle) == 0.0:
            raise MapError(f"goal ({g.x:g}, {g.y:g}) is inside obstacles[{k}]")


def map_from_dict(d: Any, source: str = "<dict>") -> Map:
    """Build and validate a map from its YAML mapping (angles in degrees).

    Args:
        d: The parsed YAML document.
        source: Name used in error messages, usually the file path.

    Raises:
        MapError: Anything malformed; the message starts with ``source``.
    """
    try:
        m = _parse_map(d)
        _check_layout(m)
    except MapError as exc:
        raise MapError(f"{source}: {exc}") from None
    return m


def _degrees(rad: float) -> float:
    """Degrees that convert back to exactly ``rad``, as short as possible, so saved maps round-trip."""
    deg = math.degrees(rad)
    for digits in range(16):
        if math.radians(round(deg, digits)) == rad:
            return round(deg, digits)
    return deg


def _obstacle_to_dict(o: Obstacle) -> dict[str, Any]:
    if isinstance(o, Circle):
        return {
            "shape": "circle",
            "x": float(o.x),
            "y": float(o.y),
            "radius": float(o.radius),
            "height": float(o.height),
        }
    return {
        "shape": "polygon",
        "points": [[float(x), float(y)] for x, y in o.points],
        "height": float(o.height),
    }


def map_to_dict(m: Map) -> dict[str, Any]:
    """The YAML mapping of a map (angles in degrees); :func:`map_from_dict` inverts it exactly."""
    d: dict[str, Any] = {"name": m.name}
    if m.description:
        d["description"] = m.description
    d["size"] = [float(m.size[0]), float(m.size[1])]
    d["altitude"] = float(m.altitude)
    d["start"] = {"x": float(m.start.x), "y": float(m.start.y), "heading": _degrees(m.start.heading)}
    d["goal"] = {"x": float(m.goal.x), "y": float(m.goal.y), "radius": float(m.goal.radius)}
    if m.current is not None:
        d["current"] = {"speed": float(m.current.speed), "direction": _degrees(m.current.direction)}
    d["obstacles"] = [_obstacle_to_dict(o) for o in m.obstacles]
    return d


def save_map(m: Map, path: str | os.PathLike[str]) -> None:
    """Write a map as YAML, one obstacle per line."""
    d = map_to_dict(m)
    obstacles = d.pop("obstacles")
    text = yaml.safe_dump(d, sort_keys=False, default_flow_style=None, width=_YAML_WIDTH, allow_unicode=True)
    lines = [
        "  - " + yaml.safe_dump(o, sort_keys=False, default_flow_style=True, width=_YAML_WIDTH).strip()
        for o in obstacles
    ]
    text += "obstacles:" + ("\n" + "\n".join(lines) if lines else " []") + "\n"
    Path(path).write_text(text, encoding="utf-8")


def _read_text(file: Traversable, source: str) -> str:
    try:
        return file.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise MapError(f"{source}: not a UTF-8 text file") from None
    except OSError as exc:
        raise MapError(f"{source}: cannot read the file ({exc.strerror or exc})") from None


def _load_yaml(text: str, source: str) -> dict[str, Any]:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise MapError(f"{source}: not valid YAML ({' '.join(str(exc).split())})") from None
    if not isinstance(data, dict):
        raise MapError(f"{source}: expected a YAML mapping at the top level, got {type(data).__name__}")
    return data


def load_map(path: str | os.PathLike[str]) -> Map:
    """Load and validate a YAML map file.

    Raises:
        MapError: The file cannot be read, is not YAML, or describes a malformed map.
    """
    source = os.fspath(path)
    return map_from_dict(_load_yaml(_read_text(Path(path), source), source), source)


# -- rasterisation and paths ---------------------------------------------------------------------


def _grid_shape(m: Map, resolution: float) -> tuple[int, int]:
    if not (math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution must be a positive number, got {resolution!r}")
    # The tolerance keeps an exact multiple (120 m / 0.25 m) from gaining a sliver column.
    return math.ceil(m.size[1] / resolution - 1e-9), math.ceil(m.size[0] / resolution - 1e-9)


def _window_cells(
    shape: tuple[int, int], resolution: float, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The cells whose centres lie in boxes ``lo`` = (xmin, ymin) .. ``hi`` = (xmax, ymax), one box per row.

    Returns, for all boxes' cells in one list: the box's index, the cell's row and column, and the
    x and y of its centre.
    """
    first = np.ceil(lo / resolution - 0.5)
    last = np.floor(hi / resolution - 0.5) + 1
    # Clipping both ends to the grid keeps every non-empty window as it is and every empty one empty.
    ny, nx = shape
    i0, i1 = np.clip(first[:, 1], 0, ny).astype(np.intp), np.clip(last[:, 1], 0, ny).astype(np.intp)
    j0, j1 = np.clip(first[:, 0], 0, nx).astype(np.intp), np.clip(last[:, 0], 0, nx).astype(np.intp)
    cols = np.maximum(j1 - j0, 0)
    count = np.maximum(i1 - i0, 0) * cols
    k = np.repeat(np.arange(count.size), count)
    r, c = np.divmod(np.arange(k.size) - np.repeat(np.cumsum(count) - count, count), cols[k])
    i, j = i0[k] + r, j0[k] + c
    return k, i, j, (j + 0.5) * resolution, (i + 0.5) * resolution


# The fills test the cells of all shapes at once; per cell they compute exactly what filling one
# shape at a time over its own window did.


def _fill_circles(grid: np.ndarray, resolution: float, circles: Sequence[Circle]) -> None:
    c = np.array([(o.x, o.y, o.radius) for o in circles], dtype=float)
    r2 = np.array([o.radius**2 for o in circles], dtype=float)  # Python's power, as one circle at a time
    k, i, j, x, y = _window_cells(grid.shape, resolution, c[:, :2] - c[:, 2:], c[:, :2] + c[:, 2:])
    inside = (x - c[k, 0]) ** 2 + (y - c[k, 1]) ** 2 <= r2[k]
    grid[i[inside], j[inside]] = True


def _fill_convex(grid: np.ndarray, resolution: float, parts: Sequence[Sequence[Point]]) -> None:
    """Fill counter-clockwise convex polygons."""
    sizes = np.array([len(part) for part in parts])
    vertices = np.array(list(itertools.chain.from_iterable(itertools.chain.from_iterable(parts))), dtype=float)
    # Every part padded to n vertices by repeating its last one: the added edges have length 0, and
    # their test (0 >= 0) passes everywhere.
    n = int(sizes.max())
    first = np.cumsum(sizes) - sizes
    p = vertices.reshape(-1, 2)[first[:, None] + np.minimum(np.arange(n), sizes[:, None] - 1)]  # (parts, n, 2)
    k, i, j, x, y = _window_cells(grid.shape, resolution, p.min(axis=1), p.max(axis=1))
    e = (np.roll(p, -1, axis=1) - p)[k]
    q = p[k]
    # The inside lies left of every edge: ex (y - py) - ey (x - px) >= 0.
    inside = np.all(e[:, :, 0] * (y[:, None] - q[:, :, 1]) - e[:, :, 1] * (x[:, None] - q[:, :, 0]) >= 0, axis=1)
    grid[i[inside], j[inside]] = True


def rasterize(m: Map, resolution: float, hull_radius: float = HULL_RADIUS, collidable_only: bool = True) -> np.ndarray:
    """Occupancy grid of the map.

    Args:
        m: The map.
        resolution: Cell size [m]; cell ``(i, j)`` has its centre at ``((j + 0.5) r, (i + 0.5) r)``.
        hull_radius: Decides which obstacles are collidable.
        collidable_only: Leave out obstacles the vehicle passes over.

    Returns:
        Bool array ``(ny, nx)``, True where an obstacle covers the cell centre.
    """
    grid = np.zeros(_grid_shape(m, resolution), dtype=bool)
    obstacles = [o for o in m.obstacles if not collidable_only or m.collidable(o, hull_radius)]
    circles = [o for o in obstacles if isinstance(o, Circle)]
    parts = [part for o in obstacles if not isinstance(o, Circle) for part in o.parts]
    if circles:
        _fill_circles(grid, resolution, circles)
    if parts:
        _fill_convex(grid, resolution, parts)
    return grid


def clearance_grid(m: Map, resolution: float, hull_radius: float = HULL_RADIUS) -> np.ndarray:
    """Distance from each cell centre to the nearest collidable obstacle cell [m], 0 on obstacles.

    Map borders are not obstacles here (inf everywhere on an empty map); the grid itself covers only
    the map, so paths over it stay inside. Distances are between cell centres, so they overestimate
    the true clearance by up to one cell.
    """
    return _distances(rasterize(m, resolution, hull_radius), resolution)


def _distances(occupied: np.ndarray, resolution: float) -> np.ndarray:
    if not occupied.any():
        return np.full(occupied.shape, np.inf)
    return ndimage.distance_transform_edt(~occupied) * resolution


_MAX_DISC = 64  # [cells]; wider clearances fall back to the distance transform


@functools.lru_cache(maxsize=32)
def _disc(clearance: float, resolution: float) -> tuple[tuple[int, int], ...] | None:
    """Offsets ``(di, dj)`` between cells whose :func:`clearance_grid` distance is <= ``clearance``.

    That distance is ``sqrt(di² + dj²) * resolution``, computed here with the same floating-point
    operations as the distance transform; the offsets come as rows, ``(di, w)`` for ``|dj| <= w``.
    None when the disc is more than ``_MAX_DISC`` cells wide (or ``clearance`` is not a number).
    """
    if clearance < 0:
        return ()
    if not clearance / resolution <= _MAX_DISC:
        return None
    reach = int(clearance / resolution) + 1
    rows = []
    for di in range(-reach, reach + 1):
        w = -1
        while w < reach and math.sqrt(di * di + (w + 1) ** 2) * resolution <= clearance:
            w += 1
        if w >= 0:
            rows.append((di, w))
    return tuple(rows)


def _dilate(occupied: np.ndarray, disc: tuple[tuple[int, int], ...]) -> np.ndarray:
    """Cells within ``disc`` (rows ``(di, w)`` of offsets, as from :func:`_disc`) of an occupied cell."""
    ny, nx = occupied.shape
    out = np.zeros_like(occupied)
    if not occupied.any():
        return out
    widened: dict[int, np.ndarray] = {}  # occupied grown sideways by w cells, per half width w
    grown, done = occupied.copy(), 0
    for w in sorted({w for _, w in disc}):
        for d in range(done + 1, min(w, nx) + 1):
            grown[:, d:] |= occupied[:, :-d]
            grown[:, :-d] |= occupied[:, d:]
        widened[w], done = grown.copy(), w
    for di, w in disc:
        if abs(di) < ny:
            out[max(0, -di) : ny - max(0, di)] |= widened[w][max(0, di) : ny - max(0, -di)]
    return out


def _blocked(m: Map, clearance: float, resolution: float) -> np.ndarray:
    """Cells that are not free with ``clearance``: exactly ``clearance_grid(m, resolution) <= clearance``.

    Dilating the raster by the disc of cell offsets within ``clearance`` gives the same cells as the
    distance transform, for a fraction of its cost.
    """
    occupied = rasterize(m, resolution)
    disc = _disc(clearance, resolution)
    if disc is None:
        return _distances(occupied, resolution) <= clearance
    return _dilate(occupied, disc)


def _route_cells(m: Map, shape: tuple[int, int], resolution: float) -> tuple[int, np.ndarray]:
    """Flat index of the start's cell; flat indices (ascending) of the cells with centres in the goal circle."""
    ny, nx = shape
    si = min(max(int(m.start.y / resolution), 0), ny - 1)
    sj = min(max(int(m.start.x / resolution), 0), nx - 1)
    g, r = m.goal, m.goal.radius
    # Only cells up to one cell beyond the circle's bounding box can have their centres in it.
    i0, i1 = max(0, math.floor((g.y - r) / resolution) - 1), min(ny, math.ceil((g.y + r) / resolution) + 1)
    j0, j1 = max(0, math.floor((g.x - r) / resolution) - 1), min(nx, math.ceil((g.x + r) / resolution) + 1)
    xs = (np.arange(j0, j1) + 0.5) * resolution
    ys = (np.arange(i0, i1) + 0.5) * resolution
    rows, cols = np.nonzero((xs[None, :] - g.x) ** 2 + (ys[:, None] - g.y) ** 2 <= g.radius**2)
    # A goal smaller than a cell may contain no centre; its own cell stands in (indices wrap as numpy's do).
    gi, gj = min(int(g.y / resolution), ny - 1) % ny, min(int(g.x / resolution), nx - 1) % nx
    return si * nx + sj, np.union1d((rows + i0) * nx + cols + j0, gi * nx + gj)


def _connected(m: Map, free: np.ndarray, resolution: float) -> bool:
    start, goal = _route_cells(m, free.shape, resolution)
    goal = goal[free.flat[goal]]
    if not free.flat[start] or not goal.size:
        return False
    blocked_rows = np.flatnonzero(~free.all(axis=1))
    if not blocked_rows.size:
        return True
    blocked_cols = np.flatnonzero(~free.all(axis=0))
    # Only the box around the blocked cells, one cell wider on every side, is labelled. Every cell
    # outside it is free, and so is the box's outer ring on every side where the grid goes on: a path
    # through the outside can follow that ring instead, so cells of the box are connected in the grid
    # exactly when they are in the box, and an outside cell joins the nearest cell of the ring.
    ny, nx = free.shape
    i0, i1 = max(blocked_rows[0] - 1, 0), min(blocked_rows[-1] + 2, ny)
    j0, j1 = max(blocked_cols[0] - 1, 0), min(blocked_cols[-1] + 2, nx)
    labels, _ = ndimage.label(free[i0:i1, j0:j1], structure=np.ones((3, 3), dtype=int))

    def label(cells: np.ndarray) -> np.ndarray:
        i, j = np.divmod(cells, nx)
        return labels[np.clip(i, i0, i1 - 1) - i0, np.clip(j, j0, j1 - 1) - j0]

    return bool(np.any(label(goal) == label(np.array([start]))))


def is_feasible(m: Map, clearance: float = 0.6, resolution: float = 0.25) -> bool:
    """Whether a disc of radius ``clearance`` [m] can travel from the start to the goal circle.

    Free cells are those whose :func:`clearance_grid` value exceeds ``clearance``; they connect
    8-ways, and the start's cell must be free and connected to a free cell inside the goal circle.
    """
    return _connected(m, ~_blocked(m, clearance, resolution), resolution)


def _grid_graph(free: np.ndarray, resolution: float) -> csr_matrix:
    """8-connected graph over free cells, edges weighted by the distance between centres [m].

    Each edge appears once, from a cell to its right, down-left, down or down-right neighbour (so
    search it with ``directed=False``). Built straight as CSR, cell by cell and in that order of
    the neighbours' indices: the matrix ``coo_matrix.tocsr`` makes from the same edges.
    """
    ny, nx = free.shape
    straight, diagonal = resolution * math.hypot(0, 1), resolution * math.hypot(1, 1)
    steps = ((0, 1, straight), (1, -1, diagonal), (1, 0, straight), (1, 1, diagonal))
    has = np.zeros((ny, nx, 4), dtype=bool)  # whether a cell has an edge in each of the 4 steps
    for k, (di, dj, _) in enumerate(steps):
        src = (slice(0, ny - di), slice(max(0, -dj), nx - max(0, dj)))
        dst = (slice(di, ny), slice(max(0, dj), nx + min(0, dj)))
        has[(*src, k)] = free[src] & free[dst]
    edges = np.flatnonzero(has)  # 4 * cell + step, by cell and then by step: the CSR order
    cells, which = edges >> 2, edges & 3
    offsets = np.array([di * nx + dj for di, dj, _ in steps])
    weights = np.array([w for _, _, w in steps])
    counts = np.zeros(ny * nx, dtype=np.intp)  # edges per cell
    for step_has in has.reshape(ny * nx, 4).T:
        counts += step_has
    indptr = np.concatenate([[0], np.cumsum(counts)])
    return csr_matrix((weights[which], cells + offsets[which], indptr), shape=(ny * nx,) * 2)


_NO_CELLS = np.zeros(0, dtype=np.intp)
_NO_CELLS.flags.writeable = False


def _grid_route(m: Map, clearance: float, resolution: float) -> tuple[float, np.ndarray, int]:
    """Length of the shortest free-cell path, its cells (flat indices, read-only) and the grid width."""
    free = ~_blocked(m, clearance, resolution)
    start, goal = _route_cells(m, free.shape, resolution)
    targets = goal[free.flat[goal]]
    if not free.flat[start] or not targets.size:
        return math.inf, _NO_CELLS, free.shape[1]
    dist, pred = dijkstra(_grid_graph(free, resolution), directed=False, indices=start, return_predecessors=True)
    best = int(targets[np.argmin(dist[targets])])
    if not math.isfinite(dist[best]):
        return math.inf, _NO_CELLS, free.shape[1]
    cells = [best]
    while cells[-1] != start:
        cells.append(int(pred[cells[-1]]))
    path = np.array(cells[::-1], dtype=np.intp)
    path.flags.writeable = False
    return float(dist[best]), path, free.shape[1]


@functools.lru_cache(maxsize=256)
def _cached_route(m: Map, clearance: float, resolution: float) -> tuple[float, np.ndarray, int]:
    return _grid_route(m, clearance, resolution)


def _route(m: Map, clearance: float, resolution: float) -> tuple[float, np.ndarray, int]:
    """:func:`_grid_route`, computed once per map: maps are frozen, so equal maps share the result."""
    try:
        hash(m)
    except TypeError:  # a hand-built map holding a list: nothing to key a cache on
        return _grid_route(m, clearance, resolution)
    return _cached_route(m, clearance, resolution)


def shortest_path_length(m: Map, clearance: float = 0.6, resolution: float = 0.25) -> float:
    """Length [m] of the shortest 8-connected grid path from the start's cell into the goal circle.

    Free cells are as in :func:`is_feasible`. The path moves between cell centres in the grid's 8
    directions, so it is an upper bound of the Euclidean shortest path with the same clearance, up to
    the cell size (legs off those directions cost up to 8 % more): good enough as the reference of SPL.
    Results are cached per (map, clearance, resolution), 256 of them.

    Returns:
        The length, or inf when the goal cannot be reached.
    """
    return _route(m, clearance, resolution)[0]


def shortest_path(m: Map, clearance: float = 0.6, resolution: float = 0.25) -> np.ndarray:
    """Waypoints ``(n, 2)`` [m] of the path measured by :func:`shortest_path_length`.

    They are the centres of the path's cells, from the start's cell to the first cell in the goal
    circle; empty ``(0, 2)`` when the goal cannot be reached.
    """
    _, cells, nx = _route(m, clearance, resolution)
    i, j = np.divmod(cells, nx)
    return np.column_stack([(j + 0.5) * resolution, (i + 0.5) * resolution]).reshape(-1, 2)


def _line_blocked(m: Map, blocked: np.ndarray, resolution: float) -> bool:
    """Whether the straight start→goal segment passes a blocked cell (within the clearance of an obstacle)."""
    length = math.hypot(m.goal.x - m.start.x, m.goal.y - m.start.y)
    t = np.linspace(0.0, 1.0, max(2, math.ceil(2 * length / resolution)))
    i = np.clip(((m.start.y + t * (m.goal.y - m.start.y)) / resolution).astype(int), 0, blocked.shape[0] - 1)
    j = np.clip(((m.start.x + t * (m.goal.x - m.start.x)) / resolution).astype(int), 0, blocked.shape[1] - 1)
    return bool(np.any(blocked[i, j]))


# -- generators ----------------------------------------------------------------------------------


def _coerce(name: str, value: Any, default: Any) -> Any:
    """``value`` converted to the type of the field's ``default`` (int, float or tuple of floats)."""
    if isinstance(default, tuple):
        items = [_finite(v) for v in value] if isinstance(value, list | tuple) else []
        if len(items) != len(default) or None in items:
            raise ValueError(f"{name} must be a list of {len(default)} finite numbers, got {_show(value)}")
        return tuple(items)
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{name} must be an integer, got {_show(value)}")
        return value
    x = _finite(value)
    if x is None:
        raise ValueError(f"{name} must be a finite number, got {_show(value)}")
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
            (
                self.clearance < HULL_RADIUS,
                f"clearance must be >= the hull radius {HULL_RADIUS}, got {self.clearance}",
            ),
        ]


@dataclass(frozen=True)
class RocksParams(RouteParams):
    """Stones on the seabed (thesis test 1) between start and goal.

    Each rock is 1–3 overlapping convex blobs (each the hull of 5–9 points around a centre) inside a
    disc of diameter ``rock_size``, all of one height; the map stores every blob as its own convex
    :class:`Polygon`, so each Polygon's parts exactly tile its outline.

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
        keel = self.altitude - HULL_RADIUS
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
                self.low_fraction > 0 and h0 >= keel - _HEIGHT_MARGIN,
                f"rock_height low end must be < {keel - _HEIGHT_MARGIN:g} m for low rocks to exist, got {h0}",
            ),
            (
                h1 <= keel + _HEIGHT_MARGIN,
                f"rock_height high end must be > {keel + _HEIGHT_MARGIN:g} m, got {h1}",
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
                self.min_gap <= VEHICLE_WIDTH,
                f"min_gap must be > the vehicle width {VEHICLE_WIDTH:g} m, got {self.min_gap}",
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
                self.column_height <= self.altitude - HULL_RADIUS,
                f"column_height must be > altitude - hull radius = {self.altitude - HULL_RADIUS:g} m",
            ),
        ]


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
    return _convex_hull(zip(xs, ys, strict=True))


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
    keel = cfg.altitude - HULL_RADIUS
    h0, h1 = cfg.rock_height
    low = np.zeros(n, dtype=bool)
    low[rng.permutation(n)[: round(cfg.low_fraction * n)]] = True
    # Both heights are drawn for every rock so the draws do not depend on which rocks are low; max()
    # keeps the unused range valid when low_fraction is 0.
    low_h = rng.uniform(h0, max(h0, keel - _HEIGHT_MARGIN), n)
    high_h = rng.uniform(max(h0, keel + _HEIGHT_MARGIN), h1, n)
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
        blocked = _blocked(m, cfg.clearance, _GEN_RESOLUTION)
        # A map whose straight route is open would test nothing.
        if _connected(m, ~blocked, _GEN_RESOLUTION) and _line_blocked(m, blocked, _GEN_RESOLUTION):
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


def _clear_caches() -> None:
    """Forget cached maps and shortest paths (tests that patch the generator's internals need this)."""
    _cached_map.cache_clear()
    _cached_route.cache_clear()


def generate_rocks(seed: int, cfg: RocksParams | None = None) -> Map:
    """A field of rocks, reproducible from ``seed``.

    Layouts are redrawn from the same generator until the map is feasible (:func:`is_feasible` with
    ``cfg.clearance``) and the straight start→goal line is blocked. Like :func:`generate_map`, this
    returns a cached map when it has made the same one before.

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


def map_params(family: str, params: dict[str, Any]) -> RouteParams:
    """Validated generator parameters of ``family``; unknown families and keys raise ``ValueError``."""
    if family not in _FAMILIES:
        raise ValueError(f"unknown map family {family!r} (valid families: {', '.join(FAMILIES)})")
    cls = _FAMILIES[family][0]
    valid = [f.name for f in dataclasses.fields(cls)]
    for key in params:
        if key not in valid:
            raise ValueError(f"unknown {family} parameter {key!r} (valid parameters: {', '.join(valid)})")
    return cls(**params)


def generate_map(family: str, seed: int, **params: Any) -> Map:
    """A generated map of ``family`` ("rocks" or "columns") with generator parameters ``params``.

    The last 256 maps made are cached, keyed by family, seed and the validated parameters, so
    generating a map again (an evaluation suite, say) returns the very same object at once.

    Raises:
        ValueError: Unknown family, unknown or impossible parameter, bad seed.
        RuntimeError: No acceptable map in 50 draws.
    """
    cfg = map_params(family, params)
    # Before the cache: True == 1 and 1.0 == 1 as keys, but they are not seeds.
    _check_seed(seed)
    return _cached_map(family, seed, cfg)


# -- shipped maps and suites ---------------------------------------------------------------------


def _shipped(kind: str, name: str) -> tuple[Traversable, str]:
    file = shipped_file(kind, name)
    if file is None:
        shipped = ", ".join(shipped_names(kind)) or "none"
        raise MapError(f"unknown shipped {kind[:-1]} {name!r} (shipped: {shipped})")
    return file, f"{kind}/{name}.yaml"


def _is_path(spec: str | os.PathLike[str]) -> bool:
    return not isinstance(spec, str) or spec.endswith((".yaml", ".yml")) or "/" in spec or os.sep in spec


def shipped_map(name: str) -> Map:
    """A map shipped in ``configs/maps/{name}.yaml`` (e.g. "stone-field", "breakwater")."""
    file, source = _shipped("maps", name)
    return map_from_dict(_load_yaml(_read_text(file, source), source), source)


def resolve_map(spec: str | os.PathLike[str]) -> Map | None:
    """The map a spec names: None for a generated family, else a YAML path or a shipped map name."""
    if spec in FAMILIES:
        return None
    return load_map(spec) if _is_path(spec) else shipped_map(str(spec))


@dataclass(frozen=True)
class Suite:
    """A fixed set of generated maps for evaluation.

    Attributes:
        name: Suite name.
        family: Map family.
        seeds: Map seeds, in order.
        params: Generator parameters.
    """

    name: str
    family: str
    seeds: tuple[int, ...]
    params: dict[str, Any]

    def maps(self) -> Iterator[Map]:
        """The suite's maps, generated one at a time."""
        for seed in self.seeds:
            yield generate_map(self.family, seed, **self.params)


def _integer(d: dict[str, Any], key: str, where: str, minimum: int) -> int:
    value = d[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise MapError(_at(where, f"'{key}' must be an integer >= {minimum}, got {_show(value)}"))
    return value


def _parse_suite(d: dict[str, Any]) -> Suite:
    _check_keys(d, ("name", "family", "seeds"), ("params",), "")
    name, family, params = d["name"], d["family"], d.get("params") or {}
    if not isinstance(name, str) or not name.strip():
        raise MapError(f"'name' must be a non-empty string, got {_show(name)}")
    if family not in FAMILIES:
        raise MapError(f"unknown family {_show(family)} (valid families: {', '.join(FAMILIES)})")
    _check_keys(d["seeds"], ("start", "count"), (), "seeds")
    start, count = _integer(d["seeds"], "start", "seeds", 0), _integer(d["seeds"], "count", "seeds", 1)
    if not isinstance(params, dict):
        raise MapError(f"'params' must be a mapping, got {_show(params)}")
    try:
        map_params(family, params)
    except ValueError as exc:
        raise MapError(f"params: {exc}") from None
    return Suite(name, family, tuple(range(start, start + count)), dict(params))


def load_suite(name_or_path: str | os.PathLike[str]) -> Suite:
    """An evaluation suite: a shipped name (e.g. "rocks-eval") or a YAML path.

    The file holds ``{name, family, seeds: {start, count}, params}``.

    Raises:
        MapError: Unknown name, unreadable file or malformed suite.
    """
    if _is_path(name_or_path):
        file: Traversable = Path(name_or_path)
        source = os.fspath(name_or_path)
    else:
        file, source = _shipped("suites", str(name_or_path))
    data = _load_yaml(_read_text(file, source), source)
    try:
        return _parse_suite(data)
    except MapError as exc:
        raise MapError(f"{source}: {exc}") from None
