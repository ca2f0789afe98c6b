"""Vectorised ray casting against the map's obstacles (circles and convex polygon parts).

The sonar casts a few hundred rays per agent step, so rays are processed as numpy batches: a cheap
bounding-circle test first keeps the obstacles any ray can touch, then exact entry and exit
distances are computed for those only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .maps import Circle, Map, Polygon

__all__ = ["ObstacleSet", "RayHits"]


@dataclass(frozen=True)
class RayHits:
    """Every crossing of a ray with an obstacle, sorted by ray, then by entry distance.

    Arrays are flat, one entry per (ray, obstacle) crossing.
    """

    ray: np.ndarray  # index of the crossing's ray in the cast batch
    t_in: np.ndarray  # distance along the ray where it enters the obstacle [m]
    t_out: np.ndarray  # distance where it leaves [m]
    cos_incidence: np.ndarray  # cosine between the reversed ray and the surface normal at entry
    height: np.ndarray  # obstacle height above the seabed [m]


class ObstacleSet:
    """The obstacles of a map as arrays ready for batched ray casting.

    Each convex part of a polygon is one element; concave rocks are unions of convex parts.

    Args:
        world_map: The true map.
        which: Keep only these obstacles (indices into ``world_map.obstacles``); all if None.
    """

    def __init__(self, world_map: Map) -> None:
        circles = [o for o in world_map.obstacles if isinstance(o, Circle)]
        parts = [(np.asarray(p, dtype=float), o.height) for o in world_map.obstacles if isinstance(o, Polygon)
                 for p in o.parts]
        n_vert = max((len(p) for p, _ in parts), default=3)
        # Polygons are padded to a common vertex count by repeating their last edge: a duplicate
        # half-plane changes nothing, and fixed-size arrays keep the maths vectorised.
        normal = np.zeros((len(parts), n_vert, 2))  # outward unit normals
        vertex = np.zeros((len(parts), n_vert, 2))  # edge start points
        centre = np.zeros((len(parts), 2))
        radius = np.zeros(len(parts))
        for k, (pts, _) in enumerate(parts):
            edges = np.roll(pts, -1, axis=0) - pts
            normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)  # outward for CCW vertices
            normals /= np.linalg.norm(normals, axis=1, keepdims=True)
            pad = n_vert - len(pts)
            vertex[k] = np.vstack([pts, np.repeat(pts[-1:], pad, axis=0)])
            normal[k] = np.vstack([normals, np.repeat(normals[-1:], pad, axis=0)])
            centre[k] = pts.mean(axis=0)
            radius[k] = np.linalg.norm(pts - centre[k], axis=1).max()
        self.poly_nx, self.poly_ny = normal[..., 0].copy(), normal[..., 1].copy()  # (parts, V)
        self.poly_offset = np.einsum("pvk,pvk->pv", normal, vertex)
        # Obstacles are numbered circles first, then convex parts; a circle is its own bounding circle.
        self.n_circles = len(circles)
        self.bound_x = np.array([c.x for c in circles] + centre[:, 0].tolist())
        self.bound_y = np.array([c.y for c in circles] + centre[:, 1].tolist())
        self.bound_r = np.array([c.radius for c in circles] + radius.tolist())
        self.height = np.array([c.height for c in circles] + [h for _, h in parts], dtype=float)

    def __len__(self) -> int:
        return len(self.bound_r)

    def cast(self, origins: np.ndarray, bearings: np.ndarray, offsets: np.ndarray, max_range: float) -> RayHits | None:
        """Cast a fan of rays per ping: from ``origins[p]`` along ``bearings[p] + offsets[k]``.

        Args:
            origins: ``(P, 2)`` ping origins [m].
            bearings: ``(P,)`` ping directions [rad].
            offsets: ``(K,)`` sub-ray offsets across the beam [rad].
            max_range: Length of the rays [m].

        Returns:
            The crossings of the rays (numbered ``p * K + k``) with the obstacles, or None when no ray
            hits anything — the common case in open water, kept cheap.
        """
        candidates = self._near_fan(origins, bearings, float(np.abs(offsets).max()), max_range)
        if len(candidates) == 0:
            return None
        k = len(offsets)
        angles = (bearings[:, None] + offsets).ravel()
        dx, dy = np.cos(angles), np.sin(angles)
        ox, oy = np.repeat(origins[:, 0], k), np.repeat(origins[:, 1], k)
        # Per ray, keep the candidates whose bounding circle the ray segment passes within reach of;
        # exact crossings are then computed for these (ray, obstacle) pairs only.
        rx, ry = self.bound_x[candidates] - ox[:, None], self.bound_y[candidates] - oy[:, None]
        along = rx * dx[:, None] + ry * dy[:, None]
        r = self.bound_r[candidates]
        touch = (np.abs(rx * dy[:, None] - ry * dx[:, None]) <= r) & (along >= -r) & (along <= max_range + r)
        ray, which = np.nonzero(touch)
        if len(ray) == 0:
            return None
        obstacle = candidates[which]
        circle = obstacle < self.n_circles
        t_in, t_out, cos_inc = np.empty(len(ray)), np.empty(len(ray)), np.empty(len(ray))
        for mask, cast in ((circle, self._cast_circles), (~circle, self._cast_polygons)):
            if mask.any():
                i = ray[mask]
                t_in[mask], t_out[mask], cos_inc[mask] = cast(ox[i], oy[i], dx[i], dy[i], obstacle[mask])
        hit = t_in <= max_range
        ray, obstacle, t_in, t_out, cos_inc = ray[hit], obstacle[hit], t_in[hit], t_out[hit], cos_inc[hit]
        if len(ray) == 0:
            return None
        order = np.lexsort((t_in, ray))
        return RayHits(
            ray=ray[order],
            t_in=t_in[order],
            t_out=t_out[order],
            cos_incidence=cos_inc[order],
            height=self.height[obstacle[order]],
        )

    def _near_fan(self, origins: np.ndarray, bearings: np.ndarray, half_width: float, max_range: float) -> np.ndarray:
        """Obstacles whose bounding circle may meet some ray: one test per obstacle, not per ray.

        The pings of one agent step start within a metre of each other and sweep a narrow wedge, so a
        wedge from the middle of their origins, widened by their spread and the beam width, keeps very
        few obstacles. The few scalars are handled in plain Python, cheaper than numpy reductions.
        """
        if len(self) == 0:
            return np.zeros(0, dtype=int)
        xs, ys, bs = origins[:, 0].tolist(), origins[:, 1].tolist(), bearings.tolist()
        cx, cy = 0.5 * (min(xs) + max(xs)), 0.5 * (min(ys) + max(ys))
        spread = max(math.hypot(x - cx, y - cy) for x, y in zip(xs, ys, strict=True)) + 1e-6
        rel = [math.remainder(b - bs[0], math.tau) for b in bs]
        lo, hi = min(rel) - half_width, max(rel) + half_width
        dx, dy = self.bound_x - cx, self.bound_y - cy
        dist = np.hypot(dx, dy)
        reach = self.bound_r + spread
        near = dist <= reach + max_range
        if hi - lo < math.pi:
            off = np.abs(np.remainder(np.arctan2(dy, dx) - (bs[0] + 0.5 * (lo + hi) - math.pi), math.tau) - math.pi)
            near &= off <= 0.5 * (hi - lo) + np.arcsin(np.minimum(reach / dist, 1.0))
        return np.flatnonzero(near)

    def _cast_circles(
        self, ox: np.ndarray, oy: np.ndarray, dx: np.ndarray, dy: np.ndarray, idx: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Entry, exit and cos(incidence) of rays ``i`` with circles ``idx[i]`` (inf where missed)."""
        r = self.bound_r[idx]
        px, py = ox - self.bound_x[idx], oy - self.bound_y[idx]
        b = px * dx + py * dy
        disc = b * b - (px * px + py * py - r * r)
        root = np.sqrt(np.maximum(disc, 0.0))
        t_out = root - b
        hit = (disc >= 0) & (t_out >= 0)
        t_in = np.maximum(-b - root, 0.0)
        # cos(incidence) = -d·n with n = (p + t d) / r, the outward normal at the entry point.
        cos_inc = np.minimum(np.maximum(-(b + t_in) / r, 0.0), 1.0)
        return np.where(hit, t_in, np.inf), np.where(hit, t_out, np.inf), np.where(hit, cos_inc, 0.0)

    def _cast_polygons(
        self, ox: np.ndarray, oy: np.ndarray, dx: np.ndarray, dy: np.ndarray, idx: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Entry, exit and cos(incidence) of rays ``i`` with convex parts ``idx[i]`` (inf where missed)."""
        # Cyrus–Beck clipping: inside a convex part, n·(x - a) <= 0 holds for every edge.
        part = idx - self.n_circles
        nx, ny = self.poly_nx[part], self.poly_ny[part]  # (n, V)
        denom = nx * dx[:, None] + ny * dy[:, None]  # n·d
        num = self.poly_offset[part] - (nx * ox[:, None] + ny * oy[:, None])  # n·a - n·o
        # A ray parallel to an edge gets a tiny positive n·d: outside that edge (num < 0) it then
        # "exits" at a large negative t and misses, inside it exits at a large positive t, as it should.
        denom[denom == 0.0] = 1e-30
        t = num / denom
        entering = denom < 0
        t_enter = np.where(entering, t, -np.inf)
        k_enter = t_enter.argmax(axis=1)
        rows = np.arange(len(part))
        t_in = t_enter[rows, k_enter]
        t_out = np.where(entering, np.inf, t).min(axis=1)
        hit = (t_in <= t_out) & (t_out >= 0)
        # A ray starting inside a part (no entering edge ahead) enters at 0 with no defined facet.
        cos_inc = np.where(hit & (t_in >= 0), np.minimum(-denom[rows, k_enter], 1.0), 0.0)
        return np.where(hit, np.maximum(t_in, 0.0), np.inf), np.where(hit, t_out, np.inf), cos_inc
