"""Mechanically scanned imaging sonar (MSIS) in 2.5D: head scheduling, beam ensonification, intensity.

The vehicle moves in a horizontal plane at ``altitude`` above a flat seabed; obstacles are vertical
prisms with a height. Each ping fans ``sub_rays`` horizontal rays across the beam width. Along each
ray the vertical aperture is treated exactly rather than by sampling elevations: an obstacle's face
is hit by the elevations that reach it below its top and above the seabed and above whatever blocks
lower rays in front of it; a low obstacle's flat top catches the next elevations; the seabed returns
at every slant range ``r`` whose depression ``asin(altitude / r)`` is inside the aperture and not
shadowed. Each surface patch returns over its slant-range interval with the mean ``cos(incidence)``
of the patch, so shadows and the seabed onset at ``altitude / sin(aperture / 2)`` fall out of the
geometry.

Two intensity models turn the ensonified surfaces into 8-bit bins:

* ``thesis`` — the mean of ``sin(grazing) = cos(incidence)`` over the surfaces returning in a bin,
  scaled to 0–255, as the thesis computed it (its chapter 4.2), with its bugs fixed: incidence from
  the true surface normal instead of sorted ranges, and no cosine-rule sign error.
* ``physical`` — Lambert backscatter ``μ cos²θ`` per unit area (``μ cos θ`` per unit solid angle),
  a two-way Gaussian beam pattern, spreading and absorption loss, speckle, an additive noise floor,
  then time-varied gain and the device's dB-to-byte mapping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import SonarConfig
from .geometry import ObstacleSet, RayHits

__all__ = ["Pings", "Sonar", "SonarHead"]

_FOUR_LN2 = 4.0 * math.log(2.0)


class SonarHead:
    """Schedule of pings: when each happens and where the head points, on the sonar's own clock.

    Pings are numbered from the episode start; ping ``k`` happens at ``k * ping_period``. In ``sector``
    mode the head ping-pongs between the limits; in ``continuous`` mode it wraps.

    Args:
        config: Sonar configuration.
        start_index: Position of ping 0 within one sweep cycle (see :attr:`cycle`).
        max_batch: Most pings one :meth:`take` may return.
    """

    def __init__(self, config: SonarConfig, start_index: int = 0, max_batch: int = 64) -> None:
        self.angles = np.array(config.head_angles)
        self.period = config.ping_period
        n = len(self.angles)
        self.cycle = n if config.scan == "continuous" or n == 1 else 2 * (n - 1)
        self.start_index = start_index % self.cycle
        self.next_ping = 0
        position = np.arange(self.cycle)
        one_cycle = position if config.scan == "continuous" else np.where(position < n, position, self.cycle - position)
        # Head positions of consecutive pings are slices of the cycle repeated past any batch length.
        self._sequence = np.tile(one_cycle, 2 + max_batch // self.cycle)
        self._batch = len(self._sequence) - self.cycle

    def index(self, k: int) -> int:
        """Head position index of ping ``k``."""
        return int(self._sequence[(k + self.start_index) % self.cycle])

    def take(self, until: float) -> tuple[np.ndarray, np.ndarray]:
        """Pings due up to time ``until`` [s] not yet taken: their times and head position indices."""
        first = self.next_ping
        last = max(math.floor(until / self.period + 1e-9), first - 1)
        count = last - first + 1
        if count > self._batch:
            raise ValueError(f"{count} pings in one step; at most {self._batch} are supported")
        self.next_ping = last + 1
        at = (first + self.start_index) % self.cycle
        return np.arange(first, last + 1) * self.period, self._sequence[at : at + count]


@dataclass(slots=True)
class Pings:
    """One batch of pings (beams) and their detections. Arrays have a leading axis of length ``P``."""

    time: np.ndarray  # [s]
    head: np.ndarray  # head position index into ``SonarHead.angles``
    angle: np.ndarray  # head angle relative to the bow [rad]
    pose_true: np.ndarray  # (P, 3) true vehicle pose x, y, yaw at the ping
    pose_est: np.ndarray  # (P, 3) dead-reckoned pose at the ping
    intensity: np.ndarray  # (P, bins) uint8 echo intensities
    beam: np.ndarray  # (D,) ping index of each detection
    bin: np.ndarray  # (D,) range bin of each detection

    def __len__(self) -> int:
        return len(self.time)


class Sonar:
    """Ensonifies beams against the true map and turns the echoes into 8-bit intensities.

    Args:
        config: Sonar configuration.
        obstacles: Obstacles of the true map.
        altitude: Sonar height above the flat seabed [m].
    """

    def __init__(self, config: SonarConfig, obstacles: ObstacleSet, altitude: float) -> None:
        self.config = config
        self.obstacles = obstacles
        self.altitude = altitude
        self.half_aperture = math.radians(config.beam_height) / 2
        width = math.radians(config.beam_width)
        k = config.sub_rays
        self.offsets = np.linspace(-width / 2, width / 2, k) if k > 1 else np.zeros(1)
        self.edges = np.linspace(0.0, config.range, config.bins + 1)
        self.centres = 0.5 * (self.edges[1:] + self.edges[:-1])
        self.blanked = self.centres < config.range_min
        self.physical = config.intensity_model == "physical"
        if self.physical:
            self.h_weight = np.exp(-_FOUR_LN2 * (self.offsets / width) ** 2)
            self.mu_obstacle = 10 ** (config.backscatter_obstacle / 10)
            self.mu_seabed = 10 ** (config.backscatter_seabed / 10)
        else:
            self.h_weight = np.ones(k)
            self.mu_obstacle = self.mu_seabed = 1.0
        self.h_weight = self.h_weight / self.h_weight.sum()
        r = self.centres
        two_way_absorption = 2 * config.absorption * r
        # Spreading of an extended surface sampled per unit solid angle is 1/r² (20 log r) two-way.
        self.loss = 10 ** (-(20 * np.log10(r) + two_way_absorption) / 10)
        self.noise = 10 ** (config.noise_level / 10)
        # byte = 255 (10 log10(received) + TVG - AD_low) / AD_span, folded into a slope and an offset.
        self.byte_slope = 2550.0 / config.ad_span
        tvg_db = config.tvg_spreading * np.log10(r) + two_way_absorption
        self.byte_offset = (tvg_db - config.ad_low) * (255.0 / config.ad_span)
        self._seabed = self._seabed_terms()
        self._open_echo = self._seabed[2] * self._seabed[3]
        self._open_area = self._seabed[2]

    def _vertical_weight(self, elevation: np.ndarray) -> np.ndarray:
        if not self.physical:
            return np.ones_like(elevation)
        return np.exp(-_FOUR_LN2 * (elevation / (2 * self.half_aperture)) ** 2)

    def _seabed_terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per-bin seabed geometry, fixed for a given altitude: depression, horizontal range, weights."""
        h, a = self.altitude, self.half_aperture

        def elevation(r: np.ndarray) -> np.ndarray:
            return -np.arcsin(np.clip(h / np.maximum(r, 1e-9), 0.0, 1.0))

        e_edges = np.maximum(elevation(self.edges), -a)
        span = np.diff(e_edges)  # angular measure of the seabed annulus of each bin
        e = elevation(self.centres)
        visible = (span > 0) & (self.centres > h)
        horizontal = np.sqrt(np.maximum(self.centres**2 - h**2, 0.0))
        weight = np.where(visible, span * self._vertical_weight(e) * self.mu_seabed, 0.0)
        cos_inc = np.where(visible, h / np.maximum(self.centres, 1e-9), 0.0)
        return e, horizontal, weight, cos_inc

    def ping(self, origins: np.ndarray, bearings: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Intensities of pings from sonar positions ``origins`` (P, 2) along world ``bearings`` (P,).

        Returns:
            ``(P, bins)`` uint8 intensities.
        """
        p = len(origins)
        hits = self.obstacles.cast(origins, bearings, self.offsets, self.config.range)
        # Open seabed everywhere, then what the obstacles hide and what they return themselves.
        echo, area = self._open_echo, self._open_area
        if hits is not None:
            d_echo, d_area = self._obstacle_terms(hits, p)
            echo = echo + d_echo
            area = area + d_area
        else:
            echo = np.broadcast_to(echo, (p, len(echo)))
        if self.physical:
            return self._physical(echo, rng)
        with np.errstate(invalid="ignore", divide="ignore"):
            level = np.where(area > 1e-12, echo / area, 0.0)
        out = (255 * np.minimum(level, 1.0)).astype(np.uint8)
        out[:, self.blanked] = 0
        return out

    def _obstacle_terms(self, hits: RayHits, n_pings: int) -> tuple[np.ndarray, np.ndarray]:
        """Change to each ping's Σ weight·cos(incidence) and Σ weight caused by the obstacles.

        Works on the flat list of (ray, obstacle) crossings, sorted by ray then range, so the cost
        follows the number of crossings rather than rays × obstacles.
        """
        h, a = self.altitude, self.half_aperture
        seabed_e, seabed_d, seabed_w, seabed_cos = self._seabed
        k, n_bins = len(self.offsets), self.config.bins
        ray, d_in, d_out = hits.ray, hits.t_in, hits.t_out
        rise = hits.height - h
        low = rise < 0
        any_low = bool(low.any())
        top_near = np.arctan2(rise, d_in)  # elevation grazing the near edge of the top
        # Elevations at or below `block` are stopped by this obstacle for everything behind it.
        if any_low:
            top_far = np.arctan2(rise, d_out)  # elevation grazing the far edge of a low top
            block = np.where(low, top_far, top_near)
        else:
            block = top_near
        # Lowest elevation still open in front of each crossing: -a for the first crossing of a ray,
        # else the running maximum of the blocks before it on the same ray.
        first = np.ones(len(ray), dtype=bool)
        first[1:] = ray[1:] != ray[:-1]
        single = bool(first.all())
        prev = np.full(len(ray), -a) if single else np.maximum(_exclusive_running_max(block, first), -a)

        # Vertical face at the entry point, between the seabed, the top and what blocks in front.
        f_lo = np.maximum(prev, np.arctan2(-h, d_in))
        f_hi = np.minimum(top_near, a)
        f_mid = 0.5 * (f_lo + f_hi)
        width, mid, patch_ray = f_hi - f_lo, f_mid, ray
        r_a = d_in / np.cos(np.clip(0.0, f_lo, f_hi))
        r_b = d_in / np.cos(np.maximum(np.abs(f_lo), np.abs(f_hi)))
        cos_inc = np.cos(f_mid) * hits.cos_incidence
        if any_low:  # the flat top of a low obstacle, seen from above
            t_lo = np.maximum(prev[low], top_near[low])
            t_hi = np.minimum(top_far[low], a)
            t_mid = 0.5 * (t_lo + t_hi)
            drop = -rise[low]
            width, mid = np.concatenate([width, t_hi - t_lo]), np.concatenate([mid, t_mid])
            patch_ray = np.concatenate([ray, ray[low]])
            r_a = np.concatenate([r_a, drop / np.maximum(np.sin(-t_lo), 1e-9)])
            r_b = np.concatenate([r_b, drop / np.maximum(np.sin(-t_hi), 1e-9)])
            cos_inc = np.concatenate([cos_inc, np.sin(np.maximum(-t_mid, 0.0))])
        keep = width > 0
        patch_ray = patch_ray[keep]
        weight = width[keep] * self._vertical_weight(mid[keep]) * (self.mu_obstacle * self.h_weight[patch_ray % k])
        echo, area = self._splat(patch_ray // k, r_a[keep], r_b[keep], weight, cos_inc[keep], n_pings)

        # Seabed hidden under an obstacle or in its shadow: for each crossing a run of bins, from the
        # obstacle's range up to where the seabed rises above its block elevation.
        start = np.searchsorted(seabed_d, d_in)
        stop = np.searchsorted(seabed_e, block, side="right")
        if not single:  # runs of one ray may overlap: cut each to what the runs before it leave
            start = np.maximum(start, np.maximum(_exclusive_running_max(stop.astype(float), first), 0).astype(int))
        start = np.minimum(start, stop)
        row = n_bins + 1
        where = (ray // k) * row
        ray_weight = self.h_weight[ray % k]
        marks = np.bincount(where + start, ray_weight, minlength=n_pings * row)
        marks -= np.bincount(where + stop, ray_weight, minlength=n_pings * row)
        lost = np.cumsum(marks.reshape(n_pings, row), axis=1)[:, :n_bins] * seabed_w
        return echo - lost * seabed_cos, area - lost

    def _splat(
        self, ping: np.ndarray, r_a: np.ndarray, r_b: np.ndarray, weight: np.ndarray, cos_inc: np.ndarray, n: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Spread each patch's weight uniformly over its slant-range interval ``[r_a, r_b]``, into bins.

        Returns per ping and bin ``Σ weight·cos`` and ``Σ weight``. A patch covers few bins, so its
        bins are enumerated explicitly and summed with ``bincount``.
        """
        length, n_bins = self.config.bin_length, self.config.bins
        b0 = np.floor(r_a / length).astype(int)
        b1 = np.minimum(np.floor(r_b / length).astype(int), n_bins - 1)
        count = np.maximum(b1 - b0 + 1, 0)
        rep = np.repeat(np.arange(len(b0)), count)
        bins = b0[rep] + np.arange(len(rep)) - np.repeat(np.cumsum(count) - count, count)
        lo, hi = r_a[rep], r_b[rep]
        overlap = np.minimum(self.edges[bins + 1], hi) - np.maximum(self.edges[bins], lo)
        span = hi - lo
        # A patch of no extent (a face hit at one range) puts all its weight in its bin.
        frac = np.where(span > 1e-9, np.maximum(overlap, 0.0) / np.maximum(span, 1e-9), 1.0)
        where = ping[rep] * n_bins + bins
        w = weight[rep] * frac
        size = n * n_bins
        echo = np.bincount(where, w * cos_inc[rep], minlength=size).reshape(n, n_bins)
        area = np.bincount(where, w, minlength=size).reshape(n, n_bins)
        return echo, area

    def _physical(self, echo: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        looks = self.config.speckle_looks
        speckle = rng.standard_gamma(looks, size=echo.shape)
        received = (echo * self.loss) * speckle * (1.0 / looks) + self.noise * rng.standard_exponential(size=echo.shape)
        out = (self.byte_slope * np.log10(received + 1e-30) + self.byte_offset).clip(0.0, 255.0).astype(np.uint8)
        out[:, self.blanked] = 0
        return out


def _exclusive_running_max(values: np.ndarray, first: np.ndarray) -> np.ndarray:
    """For each entry, the maximum of the earlier entries of its run (``first`` marks run starts).

    Entries of a run start get -inf. Each run is lifted by 1e6 above the previous so one global
    running maximum never leaks across runs (values must stay well within ±1e5).
    """
    lift = 1e6 * np.cumsum(first)
    out = np.empty(len(values))
    out[1:] = np.maximum.accumulate(values + lift)[:-1] - lift[1:]
    out[first] = -np.inf
    return out
