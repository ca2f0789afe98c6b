"""Maps as YAML: parsing and validating map files, and writing maps back exactly."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from sparus_gym.checks import check_keys, finite, located, show, yaml_mapping
from sparus_gym.maps.model import HULL_RADIUS, Circle, Current, Goal, Map, MapError, Obstacle, Point, Start
from sparus_gym.maps.polygon import bounds, distance, make_polygon

if TYPE_CHECKING:
    from importlib.abc import Traversable

__all__ = ["check_mapping", "load_map", "load_yaml", "map_from_dict", "map_to_dict", "read_text", "save_map"]

_YAML_WIDTH = 10_000  # one obstacle per line in saved maps
_TOP_KEYS = (("name", "size", "altitude", "start", "goal"), ("description", "current", "obstacles"))
_SHAPE_KEYS = {"circle": ("shape", "x", "y", "radius", "height"), "polygon": ("shape", "points", "height")}


def check_mapping(d: Any, where: str, required: Sequence[str], optional: Sequence[str] = ()) -> None:
    """Raise :class:`MapError` unless ``d`` is a mapping with every ``required`` key and no others but ``optional``."""
    if not isinstance(d, dict):
        raise MapError(located(where, f"expected a mapping, got {show(d)}"))
    check_keys(d, (*required, *optional), where=where, required=required, error=MapError)


def _number(d: dict[str, Any], key: str, where: str, *, minimum: float | None = None, strict: bool = False) -> float:
    x = finite(d[key])
    if x is None:
        raise MapError(located(where, f"'{key}' must be a finite number, got {show(d[key])}"))
    if minimum is not None and (x <= minimum if strict else x < minimum):
        raise MapError(located(where, f"'{key}' must be {'>' if strict else '>='} {minimum:g}, got {x:g}"))
    return x


def _angle(d: dict[str, Any], key: str, where: str) -> float:
    """An angle in degrees, within one turn either way (further is a typo, and would not round-trip)."""
    x = _number(d, key, where)
    if abs(x) > 360.0:
        raise MapError(located(where, f"'{key}' must be an angle in degrees within [-360, 360], got {x:g}"))
    return math.radians(x)


def _pair(value: Any) -> Point | None:
    if not isinstance(value, list | tuple) or len(value) != 2:
        return None
    x, y = finite(value[0]), finite(value[1])
    return None if x is None or y is None else (x, y)


def _parse_size(value: Any) -> tuple[float, float]:
    size = _pair(value)
    if size is None or min(size) <= 0:
        raise MapError(f"'size' must be a list of two positive numbers, got {show(value)}")
    return size


def _parse_obstacle(d: Any, where: str) -> Obstacle:
    if not isinstance(d, dict):
        raise MapError(located(where, f"expected a mapping, got {show(d)}"))
    if "shape" not in d:
        raise MapError(located(where, "missing key 'shape'"))
    shape = d["shape"]
    if not isinstance(shape, str) or shape not in _SHAPE_KEYS:  # a list or mapping cannot even be looked up
        raise MapError(located(where, f"unknown shape {show(shape)} (valid shapes: {', '.join(_SHAPE_KEYS)})"))
    check_keys(d, _SHAPE_KEYS[shape], where=where, required=_SHAPE_KEYS[shape], error=MapError)
    height = _number(d, "height", where, minimum=0.0, strict=True)
    if shape == "circle":
        radius = _number(d, "radius", where, minimum=0.0, strict=True)
        return Circle(_number(d, "x", where), _number(d, "y", where), radius, height)
    raw = d["points"]
    points = [p for p in map(_pair, raw) if p is not None] if isinstance(raw, list) else []
    if not isinstance(raw, list) or len(points) != len(raw):
        raise MapError(located(where, f"'points' must be a list of [x, y] pairs of finite numbers, got {show(raw)}"))
    try:
        return make_polygon(points, height)
    except MapError as exc:
        raise MapError(located(where, str(exc))) from None


def _parse_map(d: Any) -> Map:
    check_mapping(d, "", *_TOP_KEYS)
    name, description = d["name"], d.get("description", "")
    if not isinstance(name, str) or not name.strip():
        raise MapError(f"'name' must be a non-empty string, got {show(name)}")
    if not isinstance(description, str):
        raise MapError(f"'description' must be a string, got {show(description)}")
    start, goal, current = d["start"], d["goal"], d.get("current")
    check_mapping(start, "start", ("x", "y", "heading"))
    check_mapping(goal, "goal", ("x", "y", "radius"))
    if current is not None:
        check_mapping(current, "current", ("speed", "direction"))
        current = Current(
            _number(current, "speed", "current", minimum=0.0),
            _angle(current, "direction", "current"),
        )
    obstacles = d.get("obstacles") or []
    if not isinstance(obstacles, list):
        raise MapError(f"'obstacles' must be a list, got {show(obstacles)}")
    return Map(
        name=name,
        size=_parse_size(d["size"]),
        altitude=_number(d, "altitude", "", minimum=0.0, strict=True),
        start=Start(
            _number(start, "x", "start"),
            _number(start, "y", "start"),
            _angle(start, "heading", "start"),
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
        xmin, ymin, xmax, ymax = bounds(obstacle)
        if xmax < 0 or ymax < 0 or xmin > w or ymin > h:
            raise MapError(f"obstacles[{k}]: lies entirely outside the map [0, {w:g}] x [0, {h:g}]")
        if not m.collidable(obstacle):
            continue
        if distance(s.x, s.y, obstacle) < HULL_RADIUS:
            raise MapError(f"start ({s.x:g}, {s.y:g}) is inside (or within the hull radius of) obstacles[{k}]")
        if distance(g.x, g.y, obstacle) == 0.0:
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


def read_text(file: Traversable, source: str) -> str:
    """The text of ``file``; a :class:`MapError` naming ``source`` if it cannot be read as UTF-8."""
    try:
        return file.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise MapError(f"{source}: not a UTF-8 text file") from None
    except OSError as exc:
        raise MapError(f"{source}: cannot read the file ({exc.strerror or exc})") from None


def load_yaml(text: str, source: str) -> dict[str, Any]:
    """The YAML mapping in ``text``; a :class:`MapError` naming ``source`` if it is not one."""
    return yaml_mapping(text, source, MapError)


def load_map(path: str | os.PathLike[str]) -> Map:
    """Load and validate a YAML map file.

    Raises:
        MapError: The file cannot be read, is not YAML, or describes a malformed map.
    """
    source = os.fspath(path)
    return map_from_dict(load_yaml(read_text(Path(path), source), source), source)
