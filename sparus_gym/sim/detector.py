"""Obstacle detectors on sonar beams: the thesis's peak-and-shadow rule and a threshold-and-group rule.

Both take a batch of beams ``(P, bins)`` of uint8 intensities and return the (beam, bin) indices of
detections, ordered by beam then bin. Each rule is a numba kernel that walks every beam once, bin by
bin, so one call costs about the same per beam for 7 beams or for the beams of many environments.

Each beam is read as the sonar gives it with the ring-down (the bins before ``min_range``) read as
zero and one zero bin past its end, so an echo that fills the beam's last bins still ends. A beam's
detections depend on that beam alone, never on its place in the batch.

The thesis rule reproduces ``scipy.signal.find_peaks(beam, height=min_height, distance=min_distance)``
(tests/test_detector.py checks it against scipy) with one difference scipy leaves to chance: when two
peaks of the same height are less than ``min_distance`` bins apart, scipy keeps the one that
``np.argsort`` puts last, and numpy's default sort is not stable (with AVX-512 even for a handful of
peaks), so which one survives depends on the machine and on the other peaks in the call. Here the
later (farther) one is kept, which is scipy's answer whenever its sort keeps ties in order.
"""

from __future__ import annotations

from typing import Protocol

import numba
import numpy as np

from sparus_gym.config import DetectorConfig

__all__ = ["Detector", "ThesisDetector", "ThresholdDetector", "echo_ends", "make_detector"]


class Detector(Protocol):
    """Finds obstacle echoes in beams."""

    def detect(self, intensity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Beam and bin indices of the detections in ``intensity`` (P, bins)."""
        ...


# Kernels. Each returns a (2, n) int64 array: row 0 the beams, row 1 the bins of its n detections.
# One returned array rather than two: handing an array back to Python is most of a small call's cost.


@numba.njit(cache=True)
def _grown(found, n, size):
    """A copy of ``found``'s first ``n`` detections with room for ``size``."""
    bigger = np.empty((2, max(size, 2 * found.shape[1])), dtype=np.int64)
    for k in range(n):  # a loop compiles much faster than a 2-d slice assignment
        bigger[0, k] = found[0, k]
        bigger[1, k] = found[1, k]
    return bigger


@numba.njit(cache=True)
def _keep_apart(row, peaks, m, distance, state):
    """scipy's ``distance`` rule on the ``m`` peaks of one beam (bins ascending in ``peaks``).

    The highest peak is kept and removes every peak less than ``distance`` bins from it; then the
    highest peak still undecided, and so on. Between equal heights the later peak goes first (see the
    module docstring). A peak can only remove its neighbours, so the peaks are taken in clusters, runs
    whose consecutive gaps are under ``distance``: a lone peak is kept without a search.
    ``state[t]`` ends 1 for a kept peak and 2 for a removed one.
    """
    state[:m] = 0
    start = 0
    while start < m:
        end = start + 1
        while end < m and peaks[end] - peaks[end - 1] < distance:
            end += 1
        while True:
            top = -1
            for t in range(start, end):
                # >=: the last of equal heights wins.
                if state[t] == 0 and (top < 0 or row[peaks[t]] >= row[peaks[top]]):
                    top = t
            if top < 0:
                break
            state[top] = 1
            # None of these is kept: a kept neighbour this close would already have removed top.
            t = top - 1
            while t >= start and peaks[top] - peaks[t] < distance:
                state[t] = 2
                t -= 1
            t = top + 1
            while t < end and peaks[t] - peaks[top] < distance:
                state[t] = 2
                t += 1
        start = end


@numba.njit(cache=True)
def _thesis_detections(intensity, first_bin, min_height, min_distance, shadow_level, shadow_bins):
    """Peaks of at least ``min_height``, ``min_distance`` apart, whose echo run ends in a shadow."""
    n_beams, bins = intensity.shape
    # Peaks are never adjacent (a peak's right neighbour is lower, so it starts no rise).
    peaks = np.empty(bins // 2 + 1, dtype=np.int64)
    state = np.empty(bins // 2 + 1, dtype=np.int8)
    found = np.empty((2, n_beams + 16), dtype=np.int64)  # grown when a beam's peaks may not fit
    n = 0
    for b in range(n_beams):
        row = intensity[b]
        # 1. Local maxima of at least min_height, as scipy's _local_maxima_1d and find_peaks's height
        # find them: a plateau (one or more equal bins) with a lower bin on each side gives its middle
        # bin, rounded down. The first bin has no left neighbour and is never a peak, as in scipy; the
        # ring-down bins are zero, so no peak lies in it and the first bin past it rises from zero.
        # Past the end is zero: a last bin can be a peak.
        i = max(first_bin, 1)
        prev = row[0] if first_bin < i <= bins else 0  # i > first_bin only when first_bin is 0
        m = 0
        while i < bins:
            v = row[i]
            # The height first: seabed and noise rarely reach it, so this branch is well predicted.
            if v >= min_height and v > prev:
                j = i + 1
                while j < bins and row[j] == v:
                    j += 1
                if j == bins or row[j] < v:
                    peaks[m] = (i + j - 1) // 2
                    m += 1
                i = j  # bins i..j-1 are the plateau: none of them starts a rise
            else:
                i += 1
            prev = v
        if m == 0:
            continue
        if n + m > found.shape[1]:
            found = _grown(found, n, n + m)
        # 2. find_peaks's distance. Two peaks are at least 2 bins apart, so a distance of 2 or less
        # removes none.
        if min_distance > 2:
            _keep_apart(row, peaks, m, min_distance, state)
        # 3. The shadow: the first bin at or after the peak at or below shadow_level (the end of the
        # echo run holding the peak) must start shadow_bins such bins inside the beam — past the beam
        # the sonar knows nothing. Peaks of one run share that bin, so the search resumes from it.
        shadow = -1  # first shadow bin at or after the last peak looked at (bins if none)
        shadow_ok = False
        for t in range(m):
            if min_distance > 2 and state[t] != 1:
                continue
            p = peaks[t]
            if p > shadow:
                shadow = p
                while shadow < bins and row[shadow] > shadow_level:
                    shadow += 1
                shadow_ok = shadow + shadow_bins <= bins
                k = shadow + 1
                while shadow_ok and k < shadow + shadow_bins:
                    shadow_ok = row[k] <= shadow_level
                    k += 1
            if shadow_ok:
                found[0, n] = b
                found[1, n] = p
                n += 1
    return found[:, :n].copy()


@numba.njit(cache=True)
def _threshold_detections(intensity, first_bin, threshold, gap_bins):
    """Groups of bins above ``threshold``, a new one after more than ``gap_bins`` bins, at their strongest."""
    n_beams, bins = intensity.shape
    # A group's strongest bin lies more than gap_bins past the last one's: this many fit in a beam.
    most = (bins + gap_bins) // (gap_bins + 1) + 1
    found = np.empty((2, n_beams + most), dtype=np.int64)  # grown when a beam's groups may not fit
    n = 0
    for b in range(n_beams):
        if n + most > found.shape[1]:
            found = _grown(found, n, n + most)
        row = intensity[b]
        strongest = -1  # the open group's strongest bin (its first maximum); -1 when no group is open
        top = 0  # its intensity
        last = -1  # the open group's last bin above the threshold
        i = max(first_bin, 0)
        while i < bins:
            v = row[i]
            if v > threshold:
                # A gap of gap_bins bins at or below the threshold (i - last > gap_bins) closes it.
                if strongest >= 0 and i - last > gap_bins:
                    found[0, n] = b
                    found[1, n] = strongest
                    n += 1
                    strongest = -1
                if strongest < 0 or v > top:  # >: the first maximum stays
                    strongest = i
                    top = v
                last = i
            i += 1
        if strongest >= 0:
            found[0, n] = b
            found[1, n] = strongest
            n += 1
    return found[:, :n].copy()


@numba.njit(cache=True)
def _echo_ends(intensity, level, run):  # pragma: no cover - compiled
    """Per beam: the first bin of the first ``run`` bins in a row at or below ``level`` after its first
    bin above it; the beam's length where there is none, 0 where no bin is above ``level``."""
    beams, bins = intensity.shape
    out = np.zeros(beams, dtype=np.int64)
    for p in range(beams):
        seen, quiet, end = False, 0, bins
        for b in range(bins):
            if intensity[p, b] > level:
                seen, quiet = True, 0
            elif seen:
                quiet += 1
                if quiet == run:
                    end = b - run + 1
                    break
        out[p] = end if seen else 0
    return out


def echo_ends(intensity: np.ndarray, config: DetectorConfig) -> np.ndarray:
    """Where each beam of ``intensity`` (P, bins) falls into shadow: the first bin of ``shadow_bins``
    bins in a row at or below ``shadow_level`` after its first echo (the thesis's shadow); ``bins``
    where it never does, 0 where it returned nothing at all.

    Past that bin a beam has seen nothing, which is not the same as open water: a wall at grazing
    incidence, or one inside the ring-down, gives no detection, yet throws its shadow all the same.
    """
    return _echo_ends(intensity, config.shadow_level, config.shadow_bins)


class _BeamDetector:
    """Shared set-up: the detector parameters and the ring-down bins to ignore."""

    def __init__(self, config: DetectorConfig, bin_length: float) -> None:
        self.config = config
        self.first_bin = int(np.ceil(config.min_range / bin_length - 0.5))


class ThesisDetector(_BeamDetector):
    """Peaks of at least ``min_height``, ``min_distance`` bins apart, followed by a shadow.

    As in the thesis (its chapter 4.3, ``detect_peaks(mph=110, mpd=2)`` then the zero-run check), a
    peak counts as an obstacle only if the echo run holding it ends in a shadow: at least
    ``shadow_bins`` consecutive bins at or below ``shadow_level``. An echo that merges into seabed
    clutter without a shadow is not reported — the rule's known blind spot. Peaks are those of
    ``scipy.signal.find_peaks(height=min_height, distance=min_distance)``: a plateau gives its middle
    bin, and of two peaks closer than ``min_distance`` the higher is kept (ties: module docstring).

    Args:
        config: Detector parameters.
        bin_length: Range-bin length [m], to apply ``min_range``.
    """

    def __init__(self, config: DetectorConfig, bin_length: float) -> None:
        super().__init__(config, bin_length)
        self._args = (self.first_bin, config.min_height, config.min_distance, config.shadow_level,
                      config.shadow_bins)

    def detect(self, intensity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        found = _thesis_detections(intensity, *self._args)
        return found[0], found[1]


class ThresholdDetector(_BeamDetector):
    """Bins above ``threshold`` grouped along the beam; one detection per group, at its strongest bin.

    The extraction used on real Miniking/Micron data (Mallios et al.): a group ends after ``gap_bins``
    consecutive bins at or below the threshold; bins closer than ``min_range`` are ignored. Of equal
    strongest bins the first is reported.

    Args:
        config: Detector parameters.
        bin_length: Range-bin length [m], to apply ``min_range``.
    """

    def __init__(self, config: DetectorConfig, bin_length: float) -> None:
        super().__init__(config, bin_length)
        self._args = (self.first_bin, config.threshold, config.gap_bins)

    def detect(self, intensity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        found = _threshold_detections(intensity, *self._args)
        return found[0], found[1]


def make_detector(config: DetectorConfig, bin_length: float) -> Detector:
    """The detector named by ``config.type``."""
    if config.type == "thesis":
        return ThesisDetector(config, bin_length)
    return ThresholdDetector(config, bin_length)
