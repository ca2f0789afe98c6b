"""Obstacle detectors on sonar beams: the thesis's peak-and-shadow rule and a threshold-and-group rule.

Both take a batch of beams ``(P, bins)`` of uint8 intensities and return the (beam, bin) indices of
detections. Beams are laid end to end with zero padding so one library call serves the batch.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from scipy.signal import find_peaks

from .config import DetectorConfig

__all__ = ["Detector", "ThesisDetector", "ThresholdDetector", "make_detector"]


class Detector(Protocol):
    """Finds obstacle echoes in beams."""

    def detect(self, intensity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Beam and bin indices of the detections in ``intensity`` (P, bins)."""
        ...


class _Flattened:
    """Beams laid end to end, each followed by ``pad`` zero bins, so detections never span two beams."""

    def __init__(self, intensity: np.ndarray, pad: int) -> None:
        p, b = intensity.shape
        self.row = b + pad
        flat = np.zeros((p, self.row), dtype=intensity.dtype)
        flat[:, :b] = intensity
        self.flat = flat.ravel()

    def split(self, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.divmod(index, self.row)


_NONE = (np.zeros(0, dtype=int), np.zeros(0, dtype=int))


class _BeamDetector:
    """Shared set-up: the detector parameters and the ring-down bins to ignore."""

    def __init__(self, config: DetectorConfig, bin_length: float) -> None:
        self.config = config
        self.first_bin = int(np.ceil(config.min_range / bin_length - 0.5))

    def _beams(self, intensity: np.ndarray, weakest: int) -> np.ndarray | None:
        """A copy of the beams with the ring-down zeroed, or None if no bin reaches ``weakest``."""
        beams = intensity.copy()
        beams[:, : self.first_bin] = 0
        return beams if beams.max(initial=0) >= weakest else None


class ThesisDetector(_BeamDetector):
    """Peaks of at least ``min_height``, ``min_distance`` bins apart, followed by a shadow.

    As in the thesis (its chapter 4.3, ``detect_peaks(mph=110, mpd=2)`` then the zero-run check), a
    peak counts as an obstacle only if the echo run holding it ends in a shadow: at least
    ``shadow_bins`` consecutive bins at or below ``shadow_level``. An echo that merges into seabed
    clutter without a shadow is not reported — the rule's known blind spot.

    Args:
        config: Detector parameters.
        bin_length: Range-bin length [m], to apply ``min_range``.
    """

    def detect(self, intensity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = self.config
        beams = self._beams(intensity, c.min_height)
        if beams is None:
            return _NONE
        data = _Flattened(beams, c.min_distance)
        # Two local maxima are never adjacent, so a distance of 2 or less constrains nothing; leaving
        # it out halves the cost of find_peaks.
        distance = c.min_distance if c.min_distance > 2 else None
        peaks, _ = find_peaks(data.flat, height=c.min_height, distance=distance)
        if len(peaks) == 0:
            return _NONE
        shadow = data.flat <= c.shadow_level
        # The padding is no shadow: past the range the sonar knows nothing.
        shadow.reshape(-1, data.row)[:, intensity.shape[1] :] = False
        n = len(shadow)
        # A run of shadow_bins shadow bins starts at i when the window [i, i + shadow_bins) is all shadow.
        window = np.convolve(shadow.astype(np.int32), np.ones(c.shadow_bins, dtype=np.int32))[c.shadow_bins - 1 :]
        run_start = window[:n] == c.shadow_bins
        # For each bin, the first shadow bin at or after it, and the first long-enough run start.
        idx = np.arange(n)
        big = n + 1
        next_shadow = np.minimum.accumulate(np.where(shadow, idx, big)[::-1])[::-1]
        next_run = np.minimum.accumulate(np.where(run_start, idx, big)[::-1])[::-1]
        beam_end = (peaks // data.row) * data.row + intensity.shape[1]
        keep = (next_shadow[peaks] == next_run[peaks]) & (next_shadow[peaks] < beam_end)
        return data.split(peaks[keep])


class ThresholdDetector(_BeamDetector):
    """Bins above ``threshold`` grouped along the beam; one detection per group, at its strongest bin.

    The extraction used on real Miniking/Micron data (Mallios et al.): a group ends after ``gap_bins``
    consecutive bins below the threshold; bins closer than ``min_range`` are ignored.

    Args:
        config: Detector parameters.
        bin_length: Range-bin length [m], to apply ``min_range``.
    """

    def detect(self, intensity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = self.config
        beams = self._beams(intensity, c.threshold + 1)
        if beams is None:
            return _NONE
        data = _Flattened(beams, c.gap_bins + 1)
        above = np.flatnonzero(data.flat > c.threshold)
        starts = np.concatenate([[0], np.flatnonzero(np.diff(above) > c.gap_bins) + 1])
        values = data.flat[above]
        group = np.repeat(np.arange(len(starts)), np.diff(np.append(starts, len(above))))
        strongest = values == np.maximum.reduceat(values, starts)[group]
        _, first = np.unique(group[strongest], return_index=True)
        return data.split(above[np.flatnonzero(strongest)[first]])


def make_detector(config: DetectorConfig, bin_length: float) -> Detector:
    """The detector named by ``config.type``."""
    if config.type == "thesis":
        return ThesisDetector(config, bin_length)
    return ThresholdDetector(config, bin_length)
