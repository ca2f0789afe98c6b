"""Polygon geometry: orientation tests, convex parts, validated polygons, bounds and distances."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from sparus_gym.maps.model import Circle, MapError, Obstacle, Point, Polygon

__all__ = ["bounds", "distance", "make_polygon"]

_EPS = 1e-9  # tolerance of orientation tests [m²]; maps are metre-scale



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


def bounds(obstacle: Obstacle) -> tuple[float, float, float, float]:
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


def distance(x: float, y: float, obstacle: Obstacle) -> float:
    """Distance from a point to an obstacle, 0 inside it [m]."""
    if isinstance(obstacle, Circle):
        return max(0.0, math.hypot(x - obstacle.x, y - obstacle.y) - obstacle.radius)
    return min(_convex_distance(x, y, part) for part in obstacle.parts)
