"""A move_base-style costmap built from the sonar: mark detections, clear along beams, inflate.

The grid lives in the navigation frame and covers the operating area. Each step, as
costmap_2d's obstacle layer does, the beams of the last step first clear the cells they passed
through, as far as each showed open water (its ``free_range``: to its first detection, or to where
its echo fell into shadow), and then mark the cell of their detection as lethal and the cells behind it,
in its acoustic shadow, as shadowed. Inflation follows
costmap_2d's ``computeCost``: lethal at the obstacle, inscribed within the footprint's inscribed
radius, then ``252 exp(-k (d - r_inscribed))`` out to the inflation radius
(:func:`sparus_gym.planning.route.inflation_cost`, which the observation's route plans with too).

Shadowed cells are the thesis's evidence of an obstacle: a detection is a peak followed by a shadow,
so the water just behind a detection is not known to be water. They matter along walls seen at
grazing incidence, where successive beams hit the wall metres apart: each hit's shadow runs on along
the wall's face and covers the gap to the next one, which a planner would otherwise thread into the
unknown water behind the wall. Any beam that later passes through a shadowed cell clears it, as it
clears unknown ones.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from sparus_gym.planning.route import inflation_cost

__all__ = ["FREE", "LETHAL", "SHADOW", "UNKNOWN", "SonarCostmap"]

FREE, UNKNOWN, LETHAL, SHADOW = 0, 1, 2, 3


class SonarCostmap:
    """Occupancy grid in the navigation frame with ray-cast clearing.

    Args:
        lower: Lower-left corner of the grid [m].
        upper: Upper-right corner [m].
        resolution: Cell size [m].
    """

    def __init__(self, lower: tuple[float, float], upper: tuple[float, float], resolution: float) -> None:
        self.resolution = resolution
        self.origin = np.asarray(lower, dtype=float)
        width, height = upper[0] - lower[0], upper[1] - lower[1]
        self.shape = (int(np.ceil(height / resolution)), int(np.ceil(width / resolution)))
        self.state = np.full(self.shape, UNKNOWN, dtype=np.uint8)
        self.version = 0  # bumped whenever a lethal or shadowed cell appears, or a lethal one disappears
        #: Per cell, of its latest mark: the navigation's accumulated uncertainty then [m], the time [s],
        #: and how many marks it has had since a beam last cleared it.
        self.marked_uncertainty = np.zeros(self.shape)
        self.marked_time = np.zeros(self.shape)
        self.hits = np.zeros(self.shape, dtype=np.int32)

    def cell(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Row and column of points ``xy`` (n, 2), and whether they fall inside the grid."""
        ij = np.floor((np.asarray(xy, dtype=float) - self.origin) / self.resolution).astype(int)
        inside = (ij[:, 0] >= 0) & (ij[:, 0] < self.shape[1]) & (ij[:, 1] >= 0) & (ij[:, 1] < self.shape[0])
        return ij[:, 1], ij[:, 0], inside

    def centre(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Navigation-frame centres of cells."""
        return self.origin + (np.stack([cols, rows], axis=1) + 0.5) * self.resolution

    def update(self, beams: np.ndarray, beam_width: float = 0.0, shadow_depth: float = 0.0,
               uncertainty: float = 0.0, time: float = 0.0) -> None:
        """Clear along each beam as far as it showed open water, then mark its detection and its shadow.

        Args:
            beams: Rows of ``[x, y, bearing, free_range, valid, detection_range]`` (the ``dict``
                observation's ``beams``; ``detection_range`` 0 where the beam detected nothing).
            beam_width: The sonar's horizontal beam width [rad]. An echo comes from somewhere across
                the beam, so its whole arc at the detection's range is marked (as range-sensor
                costmap layers mark a sonar cone's arc); 0 marks the acoustic axis alone.
            shadow_depth: How far behind a detection its arc's unknown cells are marked shadowed [m]
                (0: none).
            uncertainty: The navigation's position uncertainty accumulated so far [m], recorded with
                each mark: how far the estimate may since have drifted from the frame the mark was
                placed in is the growth from then to now.
            time: Now [s], recorded with each mark (for :meth:`fade`).
        """
        beams = beams[beams[:, 4] > 0]
        if len(beams) == 0:
            return
        before = self.state == LETHAL
        shadowed = np.count_nonzero(self.state == SHADOW)
        step = 0.5 * self.resolution
        # Sample every beam from its origin to just short of its free range (bresenham2D stops one
        # cell short of the end point, so a detection's own cell is not cleared).
        n = int(np.ceil(beams[:, 3].max() / step))
        t = np.arange(n) * step
        along = t[None, :] < (beams[:, 3:4] - self.resolution)
        d = np.stack([np.cos(beams[:, 2]), np.sin(beams[:, 2])], axis=1)
        points = beams[:, None, :2] + t[None, :, None] * d[:, None, :]
        r, c, inside = self.cell(points[along])
        r, c = r[inside], c[inside]
        # A lethal cell is cleared only by a beam through its middle: one grazing its corner on the way
        # through a gap (columns 0.1 m apart, say) would erase the column beside the gap.
        ray = np.broadcast_to(np.arange(len(beams))[:, None], along.shape)[along][inside]
        offset = self.centre(r, c) - beams[ray, :2]
        off_line = np.abs(offset[:, 0] * d[ray, 1] - offset[:, 1] * d[ray, 0])
        clear = (self.state[r, c] != LETHAL) | (off_line < 0.25 * self.resolution)
        self.state[r[clear], c[clear]] = FREE
        self.hits[r[clear], c[clear]] = 0
        hit = beams[:, 5] > 0
        if hit.any():
            if shadow_depth > 0:
                for behind in np.arange(1, int(np.ceil(shadow_depth / step)) + 1) * step:
                    self._mark_arcs(beams[hit], beam_width, behind, SHADOW)
            r, c = self._mark_arcs(beams[hit], beam_width)
            self.marked_uncertainty[r, c], self.marked_time[r, c] = uncertainty, time
            np.add.at(self.hits, (r, c), 1)
        if (not np.array_equal(before, self.state == LETHAL)
                or np.count_nonzero(self.state == SHADOW) > shadowed):
            self.version += 1

    def _mark_arcs(self, beams: np.ndarray, beam_width: float, behind: float = 0.0, mark: int = LETHAL
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Mark the cells under each beam's arc of ``beam_width`` at ``behind`` metres past its
        detection's range, sampled every half cell along the arc: lethal ones at the detection, and
        shadowed ones behind it where nothing is known yet. Returns the cells marked, once each."""
        ranges = beams[:, 5] + behind
        count = np.maximum(1, np.ceil(ranges * beam_width / (0.5 * self.resolution)).astype(int) + 1)
        k = np.arange(count.max())
        share = np.where(count[:, None] > 1, k[None, :] / np.maximum(count[:, None] - 1, 1), 0.5) - 0.5
        angle = beams[:, 2:3] + share * beam_width
        xy = beams[:, None, :2] + ranges[:, None, None] * np.stack([np.cos(angle), np.sin(angle)], axis=2)
        r, c, inside = self.cell(xy[k[None, :] < count[:, None]])
        r, c = r[inside], c[inside]
        if mark == SHADOW:
            keep = self.state[r, c] == UNKNOWN
            r, c = r[keep], c[keep]
        self.state[r, c] = mark
        unique = np.unique(r * self.shape[1] + c)
        return unique // self.shape[1], unique % self.shape[1]

    def fade(self, time: float, lifetime: float, persist_hits: int) -> None:
        """Forget the lethal cells marked fewer than ``persist_hits`` times whose latest mark is older
        than ``lifetime`` seconds (spatio-temporal voxel layer's decay; a wall is marked again by every
        sweep that sees it, a fish or a bubble cloud once)."""
        stale = (self.state == LETHAL) & (self.hits < persist_hits) & (time - self.marked_time > lifetime)
        if stale.any():
            self.state[stale] = UNKNOWN
            self.hits[stale] = 0
            self.version += 1

    def disc(self, xy: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Rows and columns of the cells whose centres lie within ``radius`` of ``xy``."""
        lo = np.floor((np.asarray(xy) - radius - self.origin) / self.resolution).astype(int)
        hi = np.ceil((np.asarray(xy) + radius - self.origin) / self.resolution).astype(int)
        c0, r0 = np.maximum(lo, 0)
        c1, r1 = np.minimum(hi, (self.shape[1], self.shape[0]))
        rr, cc = np.mgrid[r0:r1, c0:c1]
        centres = self.centre(rr.ravel(), cc.ravel())
        inside = np.hypot(*(centres - np.asarray(xy)).T) <= radius
        return rr.ravel()[inside], cc.ravel()[inside]

    def clear_footprint(self, xy: tuple[float, float], radius: float) -> None:
        """Mark the cells within ``radius`` of the vehicle free (it is there, so nothing else is)."""
        span = int(np.ceil(radius / self.resolution))
        r0, c0, inside = self.cell(np.array([xy]))
        if not inside[0]:
            return
        rr, cc = np.mgrid[-span : span + 1, -span : span + 1]
        disc = rr**2 + cc**2 <= span**2
        rows, cols = rr[disc] + r0[0], cc[disc] + c0[0]
        ok = (rows >= 0) & (rows < self.shape[0]) & (cols >= 0) & (cols < self.shape[1])
        if (self.state[rows[ok], cols[ok]] == LETHAL).any():
            self.version += 1
        self.state[rows[ok], cols[ok]] = FREE

    def reset_outside(self, xy: tuple[float, float], half_size: float) -> None:
        """move_base's ClearCostmapRecovery: forget lethal and shadowed cells outside a square around ``xy``."""
        r, c = np.nonzero((self.state == LETHAL) | (self.state == SHADOW))
        if len(r) == 0:
            return
        centres = self.centre(r, c)
        far = np.abs(centres - np.asarray(xy)).max(axis=1) > half_size
        if far.any():
            self.state[r[far], c[far]] = UNKNOWN
            self.version += 1

    def lethal_points(self) -> np.ndarray:
        """Centres of the lethal cells (n, 2)."""
        r, c = np.nonzero(self.state == LETHAL)
        return self.centre(r, c)

    def lethal_uncertainty(self) -> np.ndarray:
        """The accumulated uncertainty at each lethal cell's latest mark, in :meth:`lethal_points`' order [m]."""
        return self.marked_uncertainty[self.state == LETHAL]

    def obstacle_distance(self) -> np.ndarray:
        """Distance from every cell centre to the nearest lethal cell [m] (inf when there is none)."""
        lethal = self.state == LETHAL
        if not lethal.any():
            return np.full(self.shape, np.inf)
        return ndimage.distance_transform_edt(~lethal) * self.resolution

    def inflated_cost(self, inscribed: float, inflation_radius: float, scaling: float,
                      distance: np.ndarray | None = None) -> np.ndarray:
        """costmap_2d's inflation: 254 lethal, 253 inscribed, ``252 exp(-k (d - r))`` out to the radius;
        ``distance`` is :meth:`obstacle_distance` when the caller has it already."""
        d = self.obstacle_distance() if distance is None else distance
        return inflation_cost(d, inscribed, inflation_radius, scaling)
