"""Vectorised ray casting against the map's obstacles (circles and convex polygon parts).

The sonar casts a few hundred rays per agent step, so rays are processed as numpy batches: a cheap
bounding-circle test first keeps the obstacles any ray can touch, then exact entry and exit
distances are computed for those only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .maps import Circle, Map, Polygon

__all__ = ["ObstacleSet", "RayHits"]


@dataclass(frozen=True)
class RayHits:
    """Intervals where rays cross candidate obstacles, sorted by entry distance.

    Arrays have shape ``(hit rays, candidates)``; a miss has ``t_in = inf``.
    """

    ray: np.ndarray  # index of each row's ray in the cast batch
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

    def __init__(self, world_map: Map, which: list[int] | None = None) -> None:
        obstacles = [world_map.obstacles[i] for i in (which if which is not None else range(len(world_map.obstacles)))]
        circles = [o for o in obstacles if isinstance(o, Circle)]
        parts = [(np.asarray(p, dtype=float), o.height) for o in obstacles if isinstance(o, Polygon) for p in o.parts]
        self.circle_xy = np.array([[c.x, c.y] for c in circles], dtype=float).reshape(-1, 2)
        self.circle_r = np.array([c.radius for c in circles], dtype=float)
        self.circle_h = np.array([c.height for c in circles], dtype=float)
        n_vert = max((len(p) for p, _ in parts), default=3)
        # Polygons are padded to a common vertex count by repeating their last edge: a duplicate
        # half-plane changes nothing, and fixed-size arrays keep the maths vectorised.
        self.poly_a = np.zeros((len(parts), n_vert, 2))  # edge start points
        self.poly_n = np.zeros((len(parts), n_vert, 2))  # outward unit normals
        self.poly_h = np.array([h for _, h in parts], dtype=float)
        poly_c = np.zeros((len(parts), 2))
        poly_r = np.zeros(len(parts))
        for k, (pts, _) in enumerate(parts):
            edges = np.roll(pts, -1, axis=0) - pts
            normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)  # outward for CCW vertices
            normals /= np.linalg.norm(normals, axis=1, keepdims=True)
            pad = n_vert - len(pts)
            self.poly_a[k] = np.vstack([pts, np.repeat(pts[-1:], pad, axis=0)])
            self.poly_n[k] = np.vstack([normals, np.repeat(normals[-1:], pad, axis=0)])
            poly_c[k] = pts.mean(axis=0)
            poly_r[k] = np.linalg.norm(pts - poly_c[k], axis=1).max()
        self.poly_nx, self.poly_ny = self.poly_n[..., 0], self.poly_n[..., 1]
        self.poly_offset = np.einsum("pvk,pvk->pv", self.poly_n, self.poly_a)
        self.n_circles = len(circles)
        bound_xy = np.vstack([self.circle_xy, poly_c])
        self.bound_x, self.bound_y = bound_xy[:, 0], bound_xy[:, 1]
        self.bound_r = np.concatenate([self.circle_r, poly_r])
        self.height = np.concatenate([self.circle_h, self.poly_h])

    def __len__(self) -> int:
        return len(self.bound_r)

    def cast(self, origins: np.ndarray, angles: np.ndarray, max_range: float) -> RayHits | None:
        """Cast rays from ``origins`` along world ``angles`` for ``0 <= t <= max_range``.

        Args:
            origins: ``(R, 2)`` ray origins [m].
            angles: ``(R,)`` ray directions [rad].
            max_range: Length of the rays [m].

        Returns:
            The crossings of the rays that hit something (``RayHits.ray`` indexes them), or None when
            no ray hits anything — the common case in open water, kept cheap.
        """
        nearby = self._near_fan(origins, angles, max_range)
        if len(nearby) == 0:
            return None
        # x and y are handled as separate (R, 1) columns: plain ufuncs on small arrays beat einsum.
        ox, oy = origins[:, :1], origins[:, 1:]
        dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
        candidates = nearby[self._candidates(ox, oy, dx, dy, max_range, nearby)]
        if len(candidates) == 0:
            return None
        circ = candidates[candidates < self.n_circles]
        poly = candidates[candidates >= self.n_circles] - self.n_circles
        parts = []
        if len(circ):
            parts.append(self._cast_circles(ox, oy, dx, dy, circ))
        if len(poly):
            parts.append(self._cast_polygons(ox, oy, dx, dy, poly))
        if len(parts) == 1:
            t_in, t_out, cos_inc = parts[0]
        else:
            t_in, t_out, cos_inc = (np.concatenate(a, axis=1) for a in zip(*parts, strict=True))
        t_in[t_in > max_range] = np.inf
        ray = np.flatnonzero((t_in < np.inf).any(axis=1))
        if len(ray) == 0:
            return None
        height = self.height[np.concatenate([circ, poly + self.n_circles])]
        t_in, t_out, cos_inc = t_in[ray], t_out[ray], cos_inc[ray]
        if t_in.shape[1] > 1:
            order = np.argsort(t_in, axis=1)
            rows = np.arange(len(ray))[:, None]
            t_in, t_out, cos_inc, height = t_in[rows, order], t_out[rows, order], cos_inc[rows, order], height[order]
        else:
            height = np.broadcast_to(height, t_in.shape)
        return RayHits(ray=ray, t_in=t_in, t_out=t_out, cos_incidence=cos_inc, height=height)

    def _near_fan(self, origins: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
        """Obstacles that may lie in the fan of all rays: a cheap test per obstacle, not per ray.

        The rays of one agent step start within a few decimetres of each other and span a narrow
        wedge, so a wedge around their mean origin, widened by their spread, keeps very few obstacles.
        """
        if len(self) == 0:
            return np.zeros(0, dtype=int)
        centre = origins.mean(axis=0)
        spread = float(np.sqrt(((origins - centre) ** 2).sum(axis=1).max()))
        rel = np.remainder(angles - angles[0] + np.pi, 2 * np.pi) - np.pi
        lo, hi = float(rel.min()), float(rel.max())
        dx, dy = self.bound_x - centre[0], self.bound_y - centre[1]
        dist = np.sqrt(dx * dx + dy * dy)
        reach = self.bound_r + spread
        near = dist - reach <= max_range
        if hi - lo < np.pi:
            mid = angles[0] + 0.5 * (lo + hi)
            off = np.abs(np.remainder(np.arctan2(dy, dx) - mid + np.pi, 2 * np.pi) - np.pi)
            half = np.arcsin(np.minimum(reach / np.maximum(dist, 1e-9), 1.0))
            near &= off <= 0.5 * (hi - lo) + half
        return np.flatnonzero(near)

    def _candidates(
        self, ox: np.ndarray, oy: np.ndarray, dx: np.ndarray, dy: np.ndarray, max_range: float, idx: np.ndarray
    ) -> np.ndarray:
        """Positions in ``idx`` of the obstacles whose bounding circle some ray segment touches."""
        rx, ry = self.bound_x[idx] - ox, self.bound_y[idx] - oy  # (R, N)
        along = np.minimum(np.maximum(rx * dx + ry * dy, 0.0), max_range)
        cx, cy = rx - along * dx, ry - along * dy
        touch = cx * cx + cy * cy <= self.bound_r[idx] ** 2
        return np.flatnonzero(touch.any(axis=0))

    def _cast_circles(
        self, ox: np.ndarray, oy: np.ndarray, dx: np.ndarray, dy: np.ndarray, idx: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        cx, cy, r = self.circle_xy[idx, 0], self.circle_xy[idx, 1], self.circle_r[idx]
        px, py = ox - cx, oy - cy  # (R, C)
        b = px * dx + py * dy
        disc = b * b - (px * px + py * py - r * r)
        root = np.sqrt(np.maximum(disc, 0.0))
        t_out = -b + root
        hit = (disc >= 0) & (t_out >= 0)
        t_in = np.maximum(-b - root, 0.0)
        # cos(incidence) = -d·n with n = (p + t d) / r, the outward normal at the entry point.
        cos_inc = np.minimum(np.maximum(-(b + t_in) / r, 0.0), 1.0)
        return np.where(hit, t_in, np.inf), np.where(hit, t_out, np.inf), np.where(hit, cos_inc, 0.0)

    def _cast_polygons(
        self, ox: np.ndarray, oy: np.ndarray, dx: np.ndarray, dy: np.ndarray, idx: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # Cyrus–Beck clipping: inside a convex part, n·(x - a) <= 0 holds for every edge.
        nx, ny, offset = self.poly_nx[idx], self.poly_ny[idx], self.poly_offset[idx]  # (P, V)
        denom = nx[None] * dx[:, :, None] + ny[None] * dy[:, :, None]  # n·d, (R, P, V)
        num = offset[None] - (nx[None] * ox[:, :, None] + ny[None] * oy[:, :, None])  # n·a - n·o
        entering = denom < -1e-12
        exiting = denom > 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / denom
        parallel_outside = (~entering & ~exiting & (num < 0)).any(axis=2)
        t_enter = np.where(entering, t, -np.inf)
        k_enter = t_enter.argmax(axis=2)
        t_in = t_enter.max(axis=2)
        t_out = np.where(exiting, t, np.inf).min(axis=2)
        hit = (t_in <= t_out) & (t_out >= 0) & ~parallel_outside
        # A ray starting inside a part (no entering edge ahead) enters at 0 with no defined facet.
        outside = t_in >= 0
        r_idx, p_idx = np.indices(t_in.shape, sparse=True)
        cos_inc = np.where(hit & outside, np.minimum(-denom[r_idx, p_idx, k_enter], 1.0), 0.0)
        return np.where(hit, np.maximum(t_in, 0.0), np.inf), np.where(hit, t_out, np.inf), cos_inc
