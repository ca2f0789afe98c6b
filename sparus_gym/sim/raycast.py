"""The ray caster: the obstacles of a batch of worlds as arrays, and the sonar's rays cast against them
(numba kernels).

Each env of a batch has its own map. Its obstacles are laid out as *elements* — circles first, then
the convex parts of polygons (concave rocks are unions of convex parts; the polygon geometry that
makes them is :mod:`sparus_gym.maps.polygon`) — in one row of padded arrays, so one kernel call casts
the rays of every env of the batch. Circles are their own bounding circle; a part carries its outward
edge normals and offsets for Cyrus–Beck clipping, and its vertices for the hull's clearance query and
pymunk shapes (:mod:`~sparus_gym.sim.world`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from sparus_gym.jit import plain
from sparus_gym.maps import Circle, Map, Polygon

__all__ = ["ObstacleArrays", "ObstacleBatch", "ObstacleSet", "RayHits"]


@dataclass(frozen=True)
class RayHits:
    """Every crossing of a ray with an obstacle, sorted by ray, then by entry distance.

    Arrays are flat, one entry per (ray, obstacle) crossing; ``start[r]:start[r + 1]`` are the
    crossings of ray ``r``.
    """

    ray: np.ndarray  # index of the crossing's ray in the cast batch
    t_in: np.ndarray  # distance along the ray where it enters the obstacle [m]
    t_out: np.ndarray  # distance where it leaves [m]
    cos_incidence: np.ndarray  # cosine between the reversed ray and the surface normal at entry
    height: np.ndarray  # obstacle height above the seabed [m]
    start: np.ndarray  # (rays + 1,) offsets of each ray's crossings


class ObstacleArrays(NamedTuple):
    """The padded element arrays of a batch (:class:`ObstacleBatch`) as the kernels read them: row ``i``
    holds env ``i``'s elements, ``n_elem[i]`` of them real."""

    n_elem: np.ndarray  # (n,) elements of each row (ObstacleBatch.count)
    kind: np.ndarray  # (n, m) 0 circle, 1 convex part
    bound: np.ndarray  # (n, m, 3) bounding circle x, y, r [m]
    height: np.ndarray  # (n, m) above the seabed [m]
    collidable: np.ndarray  # (n, m) bool: the keel can touch it
    n_vert: np.ndarray  # (n, m) vertices of a part
    vertex: np.ndarray  # (n, m, v, 2) counter-clockwise vertices of a part
    normal: np.ndarray  # (n, m, v, 2) outward unit normal of the edge from vertex k to k + 1
    offset: np.ndarray  # (n, m, v) normal · vertex


class ObstacleSet:
    """One map's obstacles as element arrays (see the module docstring).

    Args:
        world_map: The true map.
        hull_radius: Hull radius, to tell which obstacles the keel can touch [m].
    """

    def __init__(self, world_map: Map, hull_radius: float) -> None:
        circles = [o for o in world_map.obstacles if isinstance(o, Circle)]
        polygons = [o for o in world_map.obstacles if isinstance(o, Polygon)]
        parts = [part for o in polygons for part in o.parts]
        nc, m = len(circles), len(circles) + len(parts)
        counts = np.array([len(p) for p in parts], dtype=np.int64)
        v = self.n_vert_max = int(counts.max(initial=3))
        self.kind = np.zeros(m, dtype=np.int64)  # 0 circle, 1 convex part
        self.kind[nc:] = 1
        self.n_vert = np.zeros(m, dtype=np.int64)
        self.n_vert[nc:] = counts
        self.height = np.array([o.height for o in circles] + [o.height for o in polygons for _ in o.parts], dtype=float)
        self.collidable = self.height > world_map.altitude - hull_radius  # as Map.collidable: the keel touches it
        self.bound = np.zeros((m, 3))  # bounding circle x, y, r [m]
        self.bound[:nc] = np.array([(c.x, c.y, c.radius) for c in circles]).reshape(nc, 3)
        self.vertex = np.zeros((m, v, 2))  # counter-clockwise vertices of a part
        self.normal = np.zeros((m, v, 2))  # outward unit normal of the edge from vertex k to k + 1
        self.offset = np.zeros((m, v))  # normal · vertex: inside a part, normal · x <= offset on every edge
        if parts:
            flat = np.array([xy for part in parts for xy in part], dtype=float)
            first = np.cumsum(counts) - counts
            k = np.arange(v)
            real = k < counts[:, None]
            at = first[:, None] + np.minimum(k, counts[:, None] - 1)
            after = first[:, None] + (k + 1) % counts[:, None]
            pts = flat[at]
            edges = flat[after] - pts
            normals = np.stack([edges[..., 1], -edges[..., 0]], axis=-1)  # outward for CCW vertices
            normals /= np.maximum(np.linalg.norm(normals, axis=-1, keepdims=True), 1e-300)
            pts[~real], normals[~real] = 0.0, 0.0
            self.vertex[nc:], self.normal[nc:] = pts, normals
            self.offset[nc:] = np.einsum("mvk,mvk->mv", normals, pts)
            centre = pts.sum(axis=1) / counts[:, None]
            spread = np.where(real, np.linalg.norm(pts - centre[:, None], axis=-1), 0.0)
            self.bound[nc:, :2], self.bound[nc:, 2] = centre, spread.max(axis=1)

    def __len__(self) -> int:
        return len(self.kind)


class ObstacleBatch:
    """The obstacle sets of ``n`` envs in padded rows; ``count[i]`` elements of row ``i`` are real.

    Args:
        n: Number of envs.
    """

    def __init__(self, n: int) -> None:
        self.n = n
        self.count = np.zeros(n, dtype=np.int64)
        self._allocate(16, 3)

    def _allocate(self, m: int, v: int) -> None:
        n = self.n
        old = self.__dict__.copy()
        self.kind = np.zeros((n, m), dtype=np.int64)
        self.bound = np.zeros((n, m, 3))
        self.height = np.zeros((n, m))
        self.collidable = np.zeros((n, m), dtype=np.bool_)
        self.n_vert = np.zeros((n, m), dtype=np.int64)
        self.vertex = np.zeros((n, m, v, 2))
        self.normal = np.zeros((n, m, v, 2))
        self.offset = np.zeros((n, m, v))
        if "kind" in old:  # growing: keep the rows already set
            m0, v0 = old["vertex"].shape[1:3]
            for name in ("kind", "bound", "height", "collidable", "n_vert"):
                getattr(self, name)[:, :m0] = old[name]
            for name in ("vertex", "normal", "offset"):
                getattr(self, name)[:, :m0, :v0] = old[name]
        #: The arrays above as the kernels take them (renewed when they grow).
        self.arrays = ObstacleArrays(self.count, self.kind, self.bound, self.height, self.collidable, self.n_vert,
                                     self.vertex, self.normal, self.offset)

    def set(self, row: int, obstacles: ObstacleSet) -> None:
        """Make row ``row`` hold ``obstacles``."""
        m, v = len(obstacles), obstacles.n_vert_max
        cap_m, cap_v = self.vertex.shape[1:3]
        if m > cap_m or v > cap_v:
            self._allocate(max(m, cap_m, 2 * cap_m if m > cap_m else 0), max(v, cap_v))
        self.count[row] = m
        for name in ("kind", "bound", "height", "collidable", "n_vert"):
            getattr(self, name)[row, :m] = getattr(obstacles, name)
        self.vertex[row, :m, :v] = obstacles.vertex
        self.normal[row, :m, :v] = obstacles.normal
        self.offset[row, :m, :v] = obstacles.offset

    def cast(self, env: np.ndarray, ox: np.ndarray, oy: np.ndarray, angle: np.ndarray, max_range: float) -> RayHits:
        """Cast rays ``r`` from ``(ox[r], oy[r])`` along ``angle[r]`` in the world of ``env[r]``.

        Rays must be grouped by env (all rays of an env contiguous). Returns their crossings with
        the obstacles within ``max_range``.
        """
        n_rays = len(env)
        capacity = 8 * n_rays + 64
        while True:
            out = _empty_hits(capacity)
            start = np.zeros(n_rays + 1, dtype=np.int64)
            found = cast_rays(env, ox, oy, np.cos(angle), np.sin(angle), max_range, plain(self.arrays), out, start)
            if found >= 0:
                return RayHits(out[0][:found], out[1][:found], out[2][:found], out[3][:found], out[4][:found], start)
            capacity *= 4  # more crossings than room: rare (dense fields at long range), cast again


def _empty_hits(capacity: int) -> tuple[np.ndarray, ...]:
    return (np.empty(capacity, dtype=np.int64), np.empty(capacity), np.empty(capacity), np.empty(capacity),
            np.empty(capacity))


@njit(cache=True)
def cast_rays(env, ox, oy, dx, dy, max_range, o, out, start):  # pragma: no cover - compiled
    """Crossings of every ray with the obstacles ``o`` (:class:`ObstacleArrays`) of its env, sorted per
    ray by entry distance, into ``out``: the arrays ray, entry and exit distance, cos(incidence) and
    height of :class:`RayHits`, and ``start``.

    Per env, the axis-aligned box around its rays keeps the few elements any of them can reach; each
    ray then tests those elements' bounding circles before the exact crossing. Returns the number
    of crossings, or -1 if the output arrays are too short.
    """
    o = ObstacleArrays(*o)
    count, kind, bound, n_vert, height = o.n_elem, o.kind, o.bound, o.n_vert, o.height
    normal, offset = o.normal, o.offset
    out_ray, out_in, out_out, out_cos, out_h = out
    n_rays = env.shape[0]
    capacity = out_ray.shape[0]
    candidates = np.empty(count.max() if count.shape[0] else 0, dtype=np.int64)
    found = 0
    first = 0
    while first < n_rays:
        e = env[first]
        last = first
        while last < n_rays and env[last] == e:
            last += 1
        # Box around the group's ray segments, then the elements whose bounding circle meets it.
        x0 = y0 = np.inf
        x1 = y1 = -np.inf
        for r in range(first, last):
            for x, y in ((ox[r], oy[r]), (ox[r] + max_range * dx[r], oy[r] + max_range * dy[r])):
                x0, x1, y0, y1 = min(x0, x), max(x1, x), min(y0, y), max(y1, y)
        n_cand = 0
        for m in range(count[e]):
            bx, by, br = bound[e, m, 0], bound[e, m, 1], bound[e, m, 2]
            if bx + br >= x0 and bx - br <= x1 and by + br >= y0 and by - br <= y1:
                candidates[n_cand] = m
                n_cand += 1
        for r in range(first, last):
            start[r] = found
            for c in range(n_cand):
                m = candidates[c]
                rx, ry = bound[e, m, 0] - ox[r], bound[e, m, 1] - oy[r]
                along = rx * dx[r] + ry * dy[r]
                br = bound[e, m, 2]
                if abs(rx * dy[r] - ry * dx[r]) > br or along < -br or along > max_range + br:
                    continue
                if kind[e, m] == 0:
                    t_in, t_out, cos_inc = _circle(ox[r], oy[r], dx[r], dy[r], bound[e, m, 0], bound[e, m, 1], br)
                else:
                    t_in, t_out, cos_inc = _convex(ox[r], oy[r], dx[r], dy[r], n_vert[e, m], normal[e, m], offset[e, m])
                if t_in > max_range:
                    continue
                if found >= capacity:
                    return -1
                # Insertion by entry distance; equal distances keep the element order.
                j = found
                while j > start[r] and out_in[j - 1] > t_in:
                    out_ray[j], out_in[j], out_out[j] = out_ray[j - 1], out_in[j - 1], out_out[j - 1]
                    out_cos[j], out_h[j] = out_cos[j - 1], out_h[j - 1]
                    j -= 1
                out_ray[j], out_in[j], out_out[j], out_cos[j], out_h[j] = r, t_in, t_out, cos_inc, height[e, m]
                found += 1
        first = last
    start[n_rays] = found
    return found


@njit(cache=True)
def _circle(ox, oy, dx, dy, cx, cy, radius):  # pragma: no cover - compiled
    """Entry, exit and cos(incidence) of a ray with a circle (entry inf where it misses)."""
    px, py = ox - cx, oy - cy
    b = px * dx + py * dy
    disc = b * b - (px * px + py * py - radius * radius)
    if disc < 0.0:
        return np.inf, np.inf, 0.0
    root = np.sqrt(disc)
    t_out = root - b
    if t_out < 0.0:
        return np.inf, np.inf, 0.0
    t_in = max(-b - root, 0.0)
    # cos(incidence) = -d·n with n = (p + t d) / r, the outward normal at the entry point.
    return t_in, t_out, min(max(-(b + t_in) / radius, 0.0), 1.0)


@njit(cache=True)
def _convex(ox, oy, dx, dy, n, normal, offset):  # pragma: no cover - compiled
    """Entry, exit and cos(incidence) of a ray with a convex part, by Cyrus–Beck clipping."""
    t_in, t_out, facing = -np.inf, np.inf, 0.0
    for k in range(n):
        denom = normal[k, 0] * dx + normal[k, 1] * dy  # n·d
        num = offset[k] - (normal[k, 0] * ox + normal[k, 1] * oy)  # n·a - n·o
        if denom < 0.0:  # entering through this edge
            t = num / denom
            if t > t_in:
                t_in, facing = t, -denom
        elif denom > 0.0:
            t_out = min(t_out, num / denom)
        elif num < 0.0:  # parallel to the edge and outside it
            return np.inf, np.inf, 0.0
    if t_in > t_out or t_out < 0.0:
        return np.inf, np.inf, 0.0
    # A ray starting inside a part (no entering edge ahead) enters at 0 with no defined facet.
    return max(t_in, 0.0), t_out, min(facing, 1.0) if t_in >= 0.0 else 0.0
