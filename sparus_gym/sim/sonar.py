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

Either may add spurious echoes (fish, a bubble cloud, a surface return): with probability
``spurious_rate`` a ping returns, besides what the map returns, a patch ``spurious_length`` long at a
uniformly drawn slant range, of backscatter strength ``spurious_strength`` at normal incidence over the
whole vertical aperture. It hides nothing behind it, and the detector sees it as it sees a rock.

Everything works on a batch of envs: pings are a flat list, each with the env it belongs to.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from sparus_gym.config import SonarConfig
from sparus_gym.jit import plain
from sparus_gym.sim import raycast
from sparus_gym.sim.raycast import ObstacleBatch

__all__ = ["Echoes", "Intensities", "PingSchedule", "Pings", "QuantileTable", "Sonar", "Tabulated"]

_FOUR_LN2 = 4.0 * math.log(2.0)


class PingSchedule:
    """Schedule of pings of ``n`` sonars: when each happens and where the head points, on the
    sonar's own clock.

    Pings are numbered from the episode start; ping ``k`` happens at ``k * ping_period``. In ``sector``
    mode the head ping-pongs between the limits; in ``continuous`` mode it wraps. Each env starts its
    episode at its own phase of the sweep cycle.

    Args:
        config: Sonar configuration.
        n: Number of envs.
    """

    def __init__(self, config: SonarConfig, n: int = 1) -> None:
        self.head_positions = np.array(config.head_positions)  # angles of the sweep's positions [rad]
        self.period = config.ping_period
        m = len(self.head_positions)
        self.cycle = m if config.scan == "continuous" or m == 1 else 2 * (m - 1)
        phase = np.arange(self.cycle)
        #: Head position index of each ping of one sweep cycle.
        ping_pong = np.where(phase < m, phase, self.cycle - phase)
        self.sequence = phase if config.scan == "continuous" else ping_pong
        self.start_index = np.zeros(n, dtype=np.int64)
        self.next_ping = np.zeros(n, dtype=np.int64)
        self.next_position = np.zeros(n, dtype=np.int64)  # head position index of each env's next ping

    def reset(self, row: int, start_index: int) -> None:
        """Start env ``row``'s episode with ping 0 at phase ``start_index`` of the cycle."""
        self.start_index[row] = start_index % self.cycle
        self.next_ping[row] = 0
        self.next_position[row] = self.sequence[self.start_index[row]]

    def index(self, k: np.ndarray | int, row: np.ndarray | int = 0) -> np.ndarray | int:
        """Head position index of ping ``k`` of env ``row``."""
        return self.sequence[(k + self.start_index[row]) % self.cycle]

    def take(self, until: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Pings due up to each env's time ``until`` [s] not yet taken.

        Returns:
            For each ping its env, time [s], head position index and its number among its env's
            pings of this call (grouped by env, in time order).
        """
        return _schedule(self.next_ping, self.next_position, self.start_index, np.asarray(until, dtype=np.float64),
                         self.period, self.sequence)


@njit(cache=True)
def _schedule(next_ping, next_position, start_index, until, period, sequence):  # pragma: no cover - compiled
    n = next_ping.shape[0]
    cycle = sequence.shape[0]
    count = np.zeros(n, dtype=np.int64)
    for e in range(n):
        count[e] = max(math.floor(until[e] / period + 1e-9) - next_ping[e] + 1, 0)
    total = count.sum()
    env = np.empty(total, dtype=np.int64)
    time = np.empty(total)
    position = np.empty(total, dtype=np.int64)
    slot = np.empty(total, dtype=np.int64)
    j = 0
    for e in range(n):
        for k in range(count[e]):
            ping = next_ping[e] + k
            env[j], time[j], position[j], slot[j] = e, ping * period, sequence[(ping + start_index[e]) % cycle], k
            j += 1
        next_ping[e] += count[e]
        next_position[e] = sequence[(next_ping[e] + start_index[e]) % cycle]
    return env, time, position, slot


@dataclass(slots=True)
class Pings:
    """One batch of pings (beams) and their detections. Arrays have a leading axis of length ``P``."""

    env: np.ndarray  # env index of each ping
    time: np.ndarray  # [s]
    position: np.ndarray  # head position index into ``PingSchedule.head_positions``
    angle: np.ndarray  # head angle relative to the bow [rad]
    pose_true: np.ndarray  # (P, 3) true vehicle pose x, y, yaw at the ping
    pose_est: np.ndarray  # (P, 3) dead-reckoned pose at the ping
    intensity: np.ndarray  # (P, bins) uint8 echo intensities
    beam: np.ndarray  # (D,) ping index of each detection
    bin: np.ndarray  # (D,) range bin of each detection
    echo_end: np.ndarray  # (P,) bin where each beam's echo falls into shadow (detector.echo_ends)

    def __len__(self) -> int:
        return len(self.time)

    def free_ranges(self, ranges: np.ndarray, full: float, nearest: np.ndarray | None = None) -> np.ndarray:
        """How far each beam showed open water [m], bin ``b`` lying ``ranges[b]`` metres out: to its
        nearest detection, or to where its echo fell into shadow if that is nearer (past it the beam
        saw nothing, not water), the ``full`` range if it never did, 0 if it returned nothing.
        ``nearest``: :meth:`detection_ranges`, where the caller has them already."""
        bins = self.intensity.shape[1]
        end = np.minimum(self.echo_end, bins - 1)
        seen = np.where(self.echo_end >= bins, full, np.where(self.echo_end > 0, ranges[end], 0.0))
        nearest = self.detection_ranges(ranges) if nearest is None else nearest
        return np.where(nearest > 0, np.minimum(seen, nearest), seen)

    def detection_ranges(self, ranges: np.ndarray) -> np.ndarray:
        """The range of each beam's nearest detection [m]; 0 where it detected nothing."""
        near = np.full(len(self.time), np.inf)
        np.minimum.at(near, self.beam, ranges[self.bin])
        return np.where(np.isfinite(near), near, 0.0)

    def of(self, env: int) -> Pings:
        """The pings of one env, their detections' ``beam`` renumbered within them."""
        rows = np.flatnonzero(self.env == env)
        lo = rows[0] if len(rows) else 0
        det = (self.beam >= lo) & (self.beam < lo + len(rows))
        return Pings(self.env[rows], self.time[rows], self.position[rows], self.angle[rows], self.pose_true[rows],
                     self.pose_est[rows], self.intensity[rows], self.beam[det] - lo, self.bin[det], self.echo_end[rows])


class Tabulated(NamedTuple):
    """A :class:`QuantileTable`'s arrays as the kernels read them."""

    bulk: np.ndarray  # the quantile at 2¹² + 1 evenly spaced points of u
    upper: np.ndarray  # the quantile of 1 - 2⁻ˢ, 64 points per unit of s from 12 on
    lower: np.ndarray  # the quantile of 2⁻ˢ


class Echoes(NamedTuple):
    """How a batch's beams return, as the kernels read it: the beam's geometry and each env's seabed."""

    offsets: np.ndarray  # bearing of each sub-ray from the beam's axis [rad]
    max_range: float  # [m]
    half_aperture: float  # half the vertical beam width [rad]
    physical: bool  # the ``physical`` intensity model (else ``thesis``)
    mu_obstacle: float  # the obstacles' backscatter strength
    h_weight: np.ndarray  # each sub-ray's share of the beam
    bin_length: float  # [m]
    edges: np.ndarray  # (bins + 1,) slant ranges of the bins' edges [m]
    altitude: np.ndarray  # (n,) each env's altitude over its seabed [m]
    seabed: np.ndarray  # (n, 4, bins) its seabed's depression, horizontal range, weight and cos(incidence) per bin
    spurious_rate: float  # probability that a ping returns a spurious echo
    spurious_weight: float  # its weight, as _surfaces weighs a face filling the vertical aperture
    spurious_length: float  # its extent along the beam [m]
    range_min: float  # its near end lies between this and max_range - spurious_length [m]


class Intensities(NamedTuple):
    """How echoes become bytes in the ``physical`` model, as the kernels read it."""

    loss: np.ndarray  # (bins,) two-way spreading and absorption
    speckle: tuple[np.ndarray, np.ndarray, np.ndarray]  # the Gamma speckle's Tabulated, as a plain tuple
    noise: tuple[np.ndarray, np.ndarray, np.ndarray]  # the exponential noise's Tabulated, as a plain tuple
    noise_level: float  # the noise floor's intensity
    slope: float  # bytes per neper of received intensity
    offset: np.ndarray  # (bins,) bytes added at each bin: the time-varied gain less the AD range's low end
    blanked: np.ndarray  # (bins,) bool: bins inside the minimum range read 0


class QuantileTable:
    """A distribution's quantile function, tabulated so that a draw costs one uniform and a lookup.

    Drawing Gamma and exponential variates one by one would cost more than the rest of a ping. The quantile is
    tabulated at ``2¹²`` points of ``u`` and interpolated linearly; the tails beyond ``2⁻¹²`` from
    either end are tabulated in ``-log2`` of the tail probability, 64 points per halving, down to
    ``2⁻⁴⁰``; beyond that (one draw in 10¹²) the draw is clamped.

    Args:
        ppf: The quantile function.
        isf: The inverse survival function (quantile of ``1 - q``, accurate for small ``q``).
    """

    BULK, TAIL_FROM, TAIL_TO, PER_OCTAVE = 4096, 12, 40, 64

    def __init__(self, ppf: Callable[[np.ndarray], np.ndarray], isf: Callable[[np.ndarray], np.ndarray]) -> None:
        with np.errstate(divide="ignore"):  # the quantile of 1, never used, may be infinite
            self.bulk = ppf(np.arange(self.BULK + 1) / self.BULK)
        octaves = self.TAIL_FROM + np.arange((self.TAIL_TO - self.TAIL_FROM) * self.PER_OCTAVE + 1) / self.PER_OCTAVE
        self.upper = isf(2.0**-octaves)  # quantile 1 - 2^-s, s from TAIL_FROM on
        self.lower = ppf(2.0**-octaves)  # quantile 2^-s
        self.table = Tabulated(self.bulk, self.upper, self.lower)

    @classmethod
    def speckle(cls, looks: float) -> QuantileTable:
        """Gamma(L, 1/L): fully developed speckle averaged over ``looks`` independent looks (mean 1)."""
        from scipy.special import gammainccinv, gammaincinv

        return cls(lambda u: gammaincinv(looks, u) / looks, lambda q: gammainccinv(looks, q) / looks)

    @classmethod
    def exponential(cls) -> QuantileTable:
        """The standard exponential: the intensity of Gaussian (Rayleigh-amplitude) noise."""
        return cls(lambda u: -np.log1p(-u), lambda q: -np.log(q))

    def __call__(self, u: np.ndarray) -> np.ndarray:
        """Draws for uniforms ``u`` in [0, 1)."""
        out = np.empty(u.shape)
        _quantiles(u.ravel(), self.bulk, self.upper, self.lower, out.reshape(-1))
        return out


@njit(cache=True)
def _quantiles(u, bulk, upper, lower, out):  # pragma: no cover - compiled
    for i in range(u.shape[0]):
        # The common path written out in the loop, the tail called in its branch: one function
        # holding both cost 4 times more per draw.
        out[i] = _bulk(u[i], bulk)
        if out[i] < 0.0:
            out[i] = _tail(u[i], upper, lower)


@njit(cache=True, inline="always")
def _bulk(u, bulk):  # pragma: no cover - compiled
    """Interpolated draw of ``u`` in the bulk of the table, or -1 (no draw is negative) in a tail."""
    n = bulk.shape[0] - 1
    t = u * n
    i = int(t)
    if i < 1 or i >= n - 1:
        return -1.0
    return bulk[i] + (t - i) * (bulk[i + 1] - bulk[i])


@njit(cache=True)
def _tail(u, upper, lower):  # pragma: no cover - compiled
    """A draw in either tail, by the tail probability ``2^-s``, ``PER_OCTAVE`` (64) table points per
    unit of ``s`` from ``TAIL_FROM`` (12) on."""
    if u < 0.5:
        table = lower
        tail = u
    else:
        table = upper
        tail = 1.0 - u
    s = (-math.log2(max(tail, 1e-300)) - 12.0) * 64.0
    if s <= 0.0:
        return table[0]
    j = int(s)
    if j >= table.shape[0] - 1:
        return table[-1]
    return table[j] + (s - j) * (table[j + 1] - table[j])


class Sonar:
    """Ensonifies beams against the true maps of a batch of envs and turns the echoes into 8-bit
    intensities.

    Args:
        config: Sonar configuration.
        n: Number of envs; :meth:`set_altitude` gives each its seabed geometry.
    """

    def __init__(self, config: SonarConfig, n: int = 1) -> None:
        self.config = config
        self.half_aperture = math.radians(config.beam_height) / 2
        width = math.radians(config.beam_width)
        k = config.sub_rays
        self.offsets = np.linspace(-width / 2, width / 2, k) if k > 1 else np.zeros(1)
        self.edges = np.linspace(0.0, config.range, config.bins + 1)
        self.centres = 0.5 * (self.edges[1:] + self.edges[:-1])
        self.blanked = self.centres < config.range_min
        self.physical = config.intensity_model == "physical"
        if self.physical:
            h_weight = np.exp(-_FOUR_LN2 * (self.offsets / width) ** 2)
            self.mu_obstacle = 10 ** (config.backscatter_obstacle / 10)
            self.mu_seabed = 10 ** (config.backscatter_seabed / 10)
        else:
            h_weight = np.ones(k)
            self.mu_obstacle = self.mu_seabed = 1.0
        self.h_weight = h_weight / h_weight.sum()
        r = self.centres
        two_way_absorption = 2 * config.absorption * r
        # Spreading of an extended surface sampled per unit solid angle is 1/r² (20 log r) two-way.
        self.loss = 10 ** (-(20 * np.log10(r) + two_way_absorption) / 10)
        self.noise = 10 ** (config.noise_level / 10)
        # byte = 255 (10 log10(received) + TVG - AD_low) / AD_span, folded into a slope and an offset.
        self.byte_slope = 2550.0 / config.ad_span
        tvg_db = config.tvg_spreading * np.log10(r) + two_way_absorption
        self.byte_offset = (tvg_db - config.ad_low) * (255.0 / config.ad_span)
        self.speckle = QuantileTable.speckle(config.speckle_looks)
        self.exponential = QuantileTable.exponential()
        self.altitude = np.zeros(n)
        #: Per env and bin: seabed depression angle, horizontal range, weight and cos(incidence).
        self.seabed = np.zeros((n, 4, config.bins))
        self._altitudes: dict[float, np.ndarray] = {}
        mu_spurious = 10 ** (config.spurious_strength / 10) if self.physical else 1.0
        #: A spurious echo's weight, as :func:`_surfaces` weighs a face that fills the vertical aperture.
        self.spurious_weight = 2 * self.half_aperture * mu_spurious
        #: What the kernels read of all the above.
        self.echoes = Echoes(self.offsets, config.range, self.half_aperture, self.physical, self.mu_obstacle,
                             self.h_weight, config.bin_length, self.edges, self.altitude, self.seabed,
                             config.spurious_rate, self.spurious_weight, config.spurious_length, config.range_min)
        self.intensities = Intensities(self.loss, plain(self.speckle.table), plain(self.exponential.table),
                                       self.noise, self.byte_slope / math.log(10.0), self.byte_offset, self.blanked)

    def set_altitude(self, row: int, altitude: float) -> None:
        """Env ``row`` flies at ``altitude`` above its seabed [m]."""
        self.altitude[row] = altitude
        if altitude not in self._altitudes:
            self._altitudes[altitude] = self._seabed_terms(altitude)
        self.seabed[row] = self._altitudes[altitude]

    def _vertical_weight(self, elevation: np.ndarray) -> np.ndarray:
        if not self.physical:
            return np.ones_like(elevation)
        return np.exp(-_FOUR_LN2 * (elevation / (2 * self.half_aperture)) ** 2)

    def _seabed_terms(self, h: float) -> np.ndarray:
        """Per-bin seabed geometry at altitude ``h``: depression, horizontal range, weights."""
        a = self.half_aperture

        def elevation(r: np.ndarray) -> np.ndarray:
            return -np.arcsin(np.clip(h / np.maximum(r, 1e-9), 0.0, 1.0))

        e_edges = np.maximum(elevation(self.edges), -a)
        span = np.diff(e_edges)  # angular measure of the seabed annulus of each bin
        e = elevation(self.centres)
        visible = (span > 0) & (self.centres > h)
        horizontal = np.sqrt(np.maximum(self.centres**2 - h**2, 0.0))
        weight = np.where(visible, span * self._vertical_weight(e) * self.mu_seabed, 0.0)
        cos_inc = np.where(visible, h / np.maximum(self.centres, 1e-9), 0.0)
        return np.stack([e, horizontal, weight, cos_inc])

    def ping(
        self,
        obstacles: ObstacleBatch,
        env: np.ndarray,
        origins: np.ndarray,
        bearings: np.ndarray,
        uniforms: np.ndarray,
        block: np.ndarray,
        spurious: np.ndarray | None = None,
    ) -> np.ndarray:
        """Intensities of pings from sonar positions ``origins`` (P, 2) along world ``bearings`` (P,)
        in the worlds of ``env`` (P,), grouped by env. ``uniforms`` (envs, blocks, 2, bins) in [0, 1)
        are each env's draws: ping ``p`` takes ``uniforms[env[p], block[p]]`` for the speckle and the
        noise of its bins (indexed, not gathered: a copy of a batch's draws cost more than the lookup),
        and ``spurious[env[p], block[p]]`` (envs, blocks, 2) for whether it returns a spurious echo and
        where; None: no ping does.

        Returns:
            ``(P, bins)`` uint8 intensities.
        """
        if spurious is None:
            spurious = np.ones((0, 0, 2))
        elif self.config.spurious_rate > 0 and spurious.shape[:2] != uniforms.shape[:2]:
            raise ValueError(f"spurious draws of shape {spurious.shape} for uniforms of shape {uniforms.shape}")
        return _ping(env, origins, bearings, uniforms, block, spurious, plain(obstacles.arrays), plain(self.echoes),
                     plain(self.intensities))


@njit(cache=True)
def _ping(env, origins, bearings, uniforms, block, spurious, obstacles, echoes,
          intensities):  # pragma: no cover - compiled
    """Cast the sub-rays of every ping, gather the surfaces that return (``echoes``: :class:`Echoes`), add
    the spurious echoes, and turn them into bytes (``intensities``: :class:`Intensities`)."""
    echoes, intensities = Echoes(*echoes), Intensities(*intensities)
    offsets, max_range = echoes.offsets, echoes.max_range
    k = offsets.shape[0]
    n_rays = env.shape[0] * k
    ray_env = np.empty(n_rays, dtype=np.int64)
    ox, oy, dx, dy = np.empty(n_rays), np.empty(n_rays), np.empty(n_rays), np.empty(n_rays)
    for p in range(env.shape[0]):
        for s in range(k):
            r = p * k + s
            ray_env[r], ox[r], oy[r] = env[p], origins[p, 0], origins[p, 1]
            dx[r], dy[r] = math.cos(bearings[p] + offsets[s]), math.sin(bearings[p] + offsets[s])
    capacity = 8 * n_rays + 64
    start = np.zeros(n_rays + 1, dtype=np.int64)
    while True:
        ray, t_in, t_out = np.empty(capacity, dtype=np.int64), np.empty(capacity), np.empty(capacity)
        cos_inc, hit_height = np.empty(capacity), np.empty(capacity)
        found = raycast.cast_rays(ray_env, ox, oy, dx, dy, max_range, obstacles,
                                  (ray, t_in, t_out, cos_inc, hit_height), start)
        if found >= 0:
            break
        capacity *= 4  # more crossings than room: rare (dense fields at long range), cast again
    echo, area = _surfaces(t_in, t_out, cos_inc, hit_height, start, env, echoes)
    if echoes.spurious_rate > 0.0 and spurious.shape[0] > 0:
        _spurious(echo, area, spurious, env, block, echoes)
    out = np.empty(echo.shape, dtype=np.uint8)
    if echoes.physical:
        _physical_bytes(echo, uniforms, env, block, intensities, out)
    else:
        _thesis_bytes(echo, area, intensities.blanked, out)
    return out


@njit(cache=True)
def _surfaces(t_in, t_out, cos_incidence, height, start, env, echoes):  # pragma: no cover - compiled
    """Open seabed everywhere, minus what the obstacles hide, plus what they return themselves.

    Along each sub-ray the crossings come nearest first; ``prev`` is the lowest elevation still open
    in front of a crossing (the highest block of the crossings before it, at least ``-a``).
    """
    altitude, seabed, a, physical = echoes.altitude, echoes.seabed, echoes.half_aperture, echoes.physical
    mu_obstacle, h_weight, bin_length, edges = echoes.mu_obstacle, echoes.h_weight, echoes.bin_length, echoes.edges
    n_pings = env.shape[0]
    k = h_weight.shape[0]
    n_bins = edges.shape[0] - 1
    echo = np.empty((n_pings, n_bins))
    area = np.empty((n_pings, n_bins))
    lost = np.zeros(n_bins + 1)
    for p in range(n_pings):
        e = env[p]
        h = altitude[e]
        seabed_e, seabed_d, seabed_w, seabed_cos = seabed[e, 0], seabed[e, 1], seabed[e, 2], seabed[e, 3]
        for b in range(n_bins):
            echo[p, b] = seabed_w[b] * seabed_cos[b]
            area[p, b] = seabed_w[b]
        first_lost = n_bins  # seabed bins before this one are all open: lost[:first_lost] stays 0
        for s in range(k):
            ray = p * k + s
            prev = -a
            shadow_end = 0  # first seabed bin not yet counted as hidden on this ray
            for j in range(start[ray], start[ray + 1]):
                d_in, d_out = t_in[j], t_out[j]
                rise = height[j] - h
                top_near = math.atan2(rise, d_in)  # elevation grazing the near edge of the top
                low = rise < 0.0
                top_far = math.atan2(rise, d_out) if low else top_near  # far edge of a low top
                block = top_far if low else top_near  # elevations at or below are stopped here
                # Vertical face at the entry point, between the seabed, the top and what blocks in front.
                f_lo = max(prev, math.atan2(-h, d_in))
                f_hi = min(top_near, a)
                if f_hi > f_lo:
                    mid = 0.5 * (f_lo + f_hi)
                    w = (f_hi - f_lo) * _vertical_weight(mid, a, physical) * mu_obstacle * h_weight[s]
                    r_a = d_in / math.cos(min(max(0.0, f_lo), f_hi))
                    r_b = d_in / math.cos(max(abs(f_lo), abs(f_hi)))
                    _splat(echo[p], area[p], r_a, r_b, w, math.cos(mid) * cos_incidence[j], bin_length, edges)
                if low:  # the flat top of a low obstacle, seen from above
                    t_lo = max(prev, top_near)
                    t_hi = min(top_far, a)
                    if t_hi > t_lo:
                        mid = 0.5 * (t_lo + t_hi)
                        w = (t_hi - t_lo) * _vertical_weight(mid, a, physical) * mu_obstacle * h_weight[s]
                        r_a = -rise / max(math.sin(-t_lo), 1e-9)
                        r_b = -rise / max(math.sin(-t_hi), 1e-9)
                        _splat(echo[p], area[p], r_a, r_b, w, math.sin(max(-mid, 0.0)), bin_length, edges)
                # Seabed hidden under the obstacle or in its shadow: from its range up to where the
                # seabed rises above its block elevation, less what the crossings before it hid.
                lo = max(np.searchsorted(seabed_d, d_in), shadow_end)
                hi = np.searchsorted(seabed_e, block, side="right")
                if hi > lo:
                    if lo < first_lost:
                        lost[lo:first_lost] = 0.0
                        first_lost = lo
                    lost[lo] += h_weight[s]
                    lost[hi] -= h_weight[s]
                shadow_end = max(shadow_end, hi)
                prev = max(prev, block)
        hidden = 0.0
        for b in range(first_lost, n_bins):
            hidden += lost[b]
            echo[p, b] -= hidden * seabed_w[b] * seabed_cos[b]
            area[p, b] -= hidden * seabed_w[b]
    return echo, area


@njit(cache=True)
def _spurious(echo, area, draws, env, block, echoes):  # pragma: no cover - compiled
    """Add a spurious echo to ping ``p`` where its first draw is under the rate; its second places it."""
    length, near = echoes.spurious_length, echoes.range_min
    span = echoes.max_range - length - near
    for p in range(env.shape[0]):
        u = draws[env[p], block[p]]
        if u[0] < echoes.spurious_rate:
            r = near + u[1] * span
            _splat(echo[p], area[p], r, r + length, echoes.spurious_weight, 1.0, echoes.bin_length, echoes.edges)


@njit(cache=True)
def _vertical_weight(elevation, a, physical):  # pragma: no cover - compiled
    if not physical:
        return 1.0
    return math.exp(-_FOUR_LN2 * (elevation / (2 * a)) ** 2)


@njit(cache=True)
def _splat(echo, area, r_a, r_b, weight, cos_inc, bin_length, edges):  # pragma: no cover - compiled
    """Spread a patch's weight uniformly over its slant-range interval ``[r_a, r_b]``, into bins."""
    n_bins = edges.shape[0] - 1
    span = r_b - r_a
    for b in range(math.floor(r_a / bin_length), min(math.floor(r_b / bin_length), n_bins - 1) + 1):
        # A patch of no extent (a face hit at one range) puts all its weight in its bin.
        if span > 1e-9:
            frac = max(min(edges[b + 1], r_b) - max(edges[b], r_a), 0.0) / span
        else:
            frac = 1.0
        echo[b] += weight * frac * cos_inc
        area[b] += weight * frac


@njit(cache=True)
def _thesis_bytes(echo, area, blanked, out):  # pragma: no cover - compiled
    for p in range(echo.shape[0]):
        for b in range(echo.shape[1]):
            level = echo[p, b] / area[p, b] if area[p, b] > 1e-12 else 0.0
            out[p, b] = 0 if blanked[b] else np.uint8(255 * min(max(level, 0.0), 1.0))


@njit(cache=True)
def _physical_bytes(echo, uniforms, env, block, intensities, out):  # pragma: no cover - compiled
    loss, noise_level, slope, offset = intensities.loss, intensities.noise_level, intensities.slope, intensities.offset
    blanked = intensities.blanked
    speckle, noise = Tabulated(*intensities.speckle), Tabulated(*intensities.noise)
    s_bulk, s_upper, s_lower = speckle.bulk, speckle.upper, speckle.lower
    n_bulk, n_upper, n_lower = noise.bulk, noise.upper, noise.lower
    for p in range(echo.shape[0]):
        u = uniforms[env[p], block[p]]
        for b in range(echo.shape[1]):
            received = 0.0
            if echo[p, b] != 0.0:  # a quarter of the bins (shadows, short of the seabed) return nothing
                speckle = _bulk(u[0, b], s_bulk)  # the common path in the loop, as in _quantiles
                if speckle < 0.0:
                    speckle = _tail(u[0, b], s_upper, s_lower)
                received = echo[p, b] * loss[b] * speckle
            noise = _bulk(u[1, b], n_bulk)
            if noise < 0.0:
                noise = _tail(u[1, b], n_upper, n_lower)
            received += noise_level * noise
            level = slope * math.log(received + 1e-30) + offset[b]  # slope per neper: log is cheaper than log10
            out[p, b] = 0 if blanked[b] else np.uint8(min(max(level, 0.0), 255.0))
