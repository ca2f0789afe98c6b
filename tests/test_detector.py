"""The numba detectors against hand-worked beams and against the scipy implementation they replace."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import find_peaks
from scipy.signal._peak_finding_utils import _select_by_peak_distance

from sparus_gym.config import DetectorConfig
from sparus_gym.sim.detector import ThesisDetector, ThresholdDetector, echo_ends, make_detector

# --- The reference: the scipy/numpy implementation the kernels replace, as it was (one beam per call
# below, see _per_beam). Beams are laid end to end with zero padding so one find_peaks call serves them.


def _flatten(beams: np.ndarray, pad: int) -> tuple[np.ndarray, int]:
    p, b = beams.shape
    flat = np.zeros((p, b + pad), dtype=beams.dtype)
    flat[:, :b] = beams
    return flat.ravel(), b + pad


def _ring_down(intensity: np.ndarray, first_bin: int) -> np.ndarray:
    beams = intensity.copy()
    beams[:, :first_bin] = 0
    return beams


def reference_thesis(intensity, first_bin, c: DetectorConfig, stable_ties=True):
    """Peaks of find_peaks(height, distance) whose echo run ends in a shadow of shadow_bins bins.

    With ``stable_ties`` the distance step is scipy's own (_select_by_peak_distance, what find_peaks
    calls) with the priorities made distinct so that, of equal heights, the later peak ranks higher:
    plain find_peaks breaks such ties with numpy's unstable argsort.
    """
    none = (np.zeros(0, dtype=int), np.zeros(0, dtype=int))
    beams = _ring_down(intensity, first_bin)
    if beams.max(initial=0) < c.min_height:
        return none
    flat, row = _flatten(beams, c.min_distance)
    distance = c.min_distance if c.min_distance > 2 else None
    if distance is not None and stable_ties:
        peaks, _ = find_peaks(flat, height=c.min_height)
        priority = flat[peaks] + peaks / (len(flat) + 1.0)
        peaks = peaks[_select_by_peak_distance(peaks, priority, float(distance))]
    else:
        peaks, _ = find_peaks(flat, height=c.min_height, distance=distance)
    if len(peaks) == 0:
        return none
    shadow = flat <= c.shadow_level
    shadow.reshape(-1, row)[:, intensity.shape[1]:] = False
    n = len(shadow)
    window = np.convolve(shadow.astype(np.int32), np.ones(c.shadow_bins, dtype=np.int32))[c.shadow_bins - 1:]
    run_start = window[:n] == c.shadow_bins
    idx = np.arange(n)
    big = n + 1
    next_shadow = np.minimum.accumulate(np.where(shadow, idx, big)[::-1])[::-1]
    next_run = np.minimum.accumulate(np.where(run_start, idx, big)[::-1])[::-1]
    beam_end = (peaks // row) * row + intensity.shape[1]
    keep = (next_shadow[peaks] == next_run[peaks]) & (next_shadow[peaks] < beam_end)
    return np.divmod(peaks[keep], row)


def reference_threshold(intensity, first_bin, c: DetectorConfig):
    """One detection per group of bins above threshold (gaps over gap_bins split), at its first maximum."""
    none = (np.zeros(0, dtype=int), np.zeros(0, dtype=int))
    beams = _ring_down(intensity, first_bin)
    if beams.max(initial=0) < c.threshold + 1:
        return none
    flat, row = _flatten(beams, c.gap_bins + 1)
    above = np.flatnonzero(flat > c.threshold)
    starts = np.concatenate([[0], np.flatnonzero(np.diff(above) > c.gap_bins) + 1])
    values = flat[above]
    group = np.repeat(np.arange(len(starts)), np.diff(np.append(starts, len(above))))
    strongest = values == np.maximum.reduceat(values, starts)[group]
    _, first = np.unique(group[strongest], return_index=True)
    return np.divmod(above[np.flatnonzero(strongest)[first]], row)


def _per_beam(reference, intensity, *args):
    """The reference run on each beam alone, the beam indices restored."""
    beams, bins = [], []
    for k in range(intensity.shape[0]):
        _, b = reference(intensity[k : k + 1], *args)
        beams.append(np.full(len(b), k))
        bins.append(b)
    return np.concatenate([np.zeros(0, dtype=int), *beams]), np.concatenate([np.zeros(0, dtype=int), *bins])


# --- Beams.


def _realistic(rng, p, bins):
    """Ring-down zeros, gamma-noise seabed, a few strong echoes each followed by a short shadow."""
    beams = np.clip(rng.gamma(8.0, 10.0, (p, bins)), 0, 255)
    beams[:, : rng.integers(0, 25)] = 0
    for k in range(p):
        for _ in range(rng.integers(0, 4)):
            at = rng.integers(0, bins)
            width = rng.integers(1, 4)
            beams[k, at : at + width] = rng.integers(150, 256)
            beams[k, at + width : at + width + rng.integers(0, 9)] = 0
    return beams.astype(np.uint8)


def _sparse(rng, p, bins):
    """Low background with peaks and plateaus, zero runs after some, some running to the beam end."""
    beams = rng.integers(0, 3, (p, bins)) * (rng.random((p, bins)) < 0.5)
    for k in range(p):
        for _ in range(rng.integers(0, 6)):
            at = rng.integers(0, bins)
            beams[k, at : at + rng.integers(1, 5)] = rng.choice([110, 150, 200, 255, rng.integers(0, 256)])
            if rng.random() < 0.5:
                beams[k, at + rng.integers(1, 5) : at + rng.integers(5, 12)] = 0
    return beams.astype(np.uint8)


def _beams(rng, p, bins):
    kind = rng.integers(0, 5)
    if kind == 0:
        return rng.integers(0, 256, (p, bins), dtype=np.uint8)  # noise: peaks everywhere
    if kind == 1:
        return rng.integers(0, 4, (p, bins), dtype=np.uint8)  # ties and shadows everywhere
    if kind == 2:
        return rng.integers(0, 100, (p, bins), dtype=np.uint8)  # nothing reaches the default height
    if kind == 3:
        return _sparse(rng, p, bins)
    return _realistic(rng, p, bins)


def _thesis_config(rng):
    return DetectorConfig(
        min_height=int(rng.choice([0, 1, 2, 50, 110, 150, 200, 255])),
        min_distance=int(rng.choice([1, 2, 3, 5])),
        shadow_level=int(rng.choice([0, 0, 1, 2, 60])),
        shadow_bins=int(rng.integers(1, 5)),
        min_range=float(rng.choice([0, 1, 2, 5, 30])),  # = first_bin with bin_length 1
    )


def _threshold_config(rng):
    return DetectorConfig(
        type="threshold",
        threshold=int(rng.choice([0, 1, 2, 60, 110, 150, 254, 255])),
        gap_bins=int(rng.integers(1, 6)),
        min_range=float(rng.choice([0, 1, 2, 5, 30])),
    )


def _assert_same(got, expected):
    assert got[0].dtype == np.int64 and got[1].dtype == np.int64
    assert np.array_equal(got[0], expected[0]) and np.array_equal(got[1], expected[1]), (got, expected)


# --- Random beams against the reference.


@pytest.mark.parametrize("seed", range(4))
def test_thesis_matches_scipy_on_random_beams(seed):
    rng = np.random.default_rng(seed)
    for _ in range(600):
        c = _thesis_config(rng)
        intensity = _beams(rng, int(rng.integers(1, 9)), int(rng.choice([1, 2, 3, 7, 40, 100])))
        detector = ThesisDetector(c, 1.0)
        got = detector.detect(intensity)
        _assert_same(got, _per_beam(reference_thesis, intensity, detector.first_bin, c))
        if detector.first_bin >= 1:
            # Past a ring-down, the reference's batched call is the same as beam by beam.
            _assert_same(got, reference_thesis(intensity, detector.first_bin, c))


@pytest.mark.parametrize("seed", range(4))
def test_threshold_matches_the_reference_on_random_beams(seed):
    rng = np.random.default_rng(100 + seed)
    for _ in range(600):
        c = _threshold_config(rng)
        intensity = _beams(rng, int(rng.integers(1, 9)), int(rng.choice([1, 2, 3, 7, 40, 100])))
        detector = ThresholdDetector(c, 1.0)
        got = detector.detect(intensity)
        _assert_same(got, reference_threshold(intensity, detector.first_bin, c))
        _assert_same(got, _per_beam(reference_threshold, intensity, detector.first_bin, c))


def _tied_within(beams, first_bin, c):
    """Whether two peaks of equal height lie closer than min_distance in a beam (scipy's ties)."""
    for beam in _ring_down(beams, first_bin):
        peaks, _ = find_peaks(np.append(beam, 0), height=c.min_height)
        close = np.diff(peaks) < c.min_distance
        if np.any(close & (beam[peaks[:-1]] == beam[peaks[1:]])):
            return True
    return False


def test_thesis_matches_plain_find_peaks_where_no_tie_decides():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(300):
        c = DetectorConfig(min_height=int(rng.choice([110, 150])), min_distance=int(rng.choice([3, 5])),
                           shadow_bins=int(rng.integers(1, 4)), min_range=2.0)
        intensity = _beams(rng, int(rng.integers(1, 9)), 100)
        if _tied_within(intensity, 2, c):
            continue
        checked += 1
        _assert_same(ThesisDetector(c, 1.0).detect(intensity), reference_thesis(intensity, 2, c, stable_ties=False))
    assert checked > 100


def test_many_beams_at_once_are_the_beams_one_by_one():
    rng = np.random.default_rng(3)
    intensity = _realistic(rng, 2000, 100)
    for detector in (ThesisDetector(DetectorConfig(), 0.5), ThresholdDetector(DetectorConfig(), 0.5)):
        beam, bins = detector.detect(intensity)
        assert len(beam) > 100
        assert np.all(np.diff(beam * 100 + bins) > 0)  # by beam, then bin
        for k in range(0, 2000, 97):
            _, alone = detector.detect(intensity[k : k + 1])
            assert np.array_equal(bins[beam == k], alone)


# --- Hand-worked beams (default thesis rule: height 110, distance 2, shadow: 2 bins at 0).


def _thesis(beam, bin_length=0.5, **kw):
    """Bins detected in one beam; bin_length 0.5 with min_range 1 m puts the ring-down at bins 0-1."""
    return list(ThesisDetector(DetectorConfig(**kw), bin_length).detect(np.array([beam], dtype=np.uint8))[1])


def _threshold(beam, **kw):
    detector = ThresholdDetector(DetectorConfig(type="threshold", **kw), 0.5)
    return list(detector.detect(np.array([beam], dtype=np.uint8))[1])


def _seabed(n=20):
    beam = np.full(n, 70)
    beam[:2] = 0
    return beam


def test_a_peak_whose_echo_ends_in_a_two_bin_shadow_is_detected():
    beam = _seabed()
    beam[5], beam[6], beam[7:9] = 200, 90, 0  # echo 3..6 (seabed, peak, tail), shadow 7-8
    assert _thesis(beam) == [5]


def test_a_peak_that_merges_into_seabed_clutter_is_not_detected():
    beam = _seabed()
    beam[5] = 200
    assert _thesis(beam) == []
    assert _threshold(beam) == [5]


def test_the_shadow_must_be_shadow_bins_long_and_at_or_below_the_level():
    beam = _seabed()
    beam[5], beam[7] = 200, 0  # a one-bin shadow
    assert _thesis(beam) == []
    assert _thesis(beam, shadow_bins=1) == [5]
    beam[8] = 3
    assert _thesis(beam) == []
    assert _thesis(beam, shadow_level=3) == [5]


def test_only_the_first_shadow_after_the_peak_counts():
    beam = _seabed()
    beam[5], beam[7], beam[10:14] = 200, 0, 0  # one bin of shadow, more echo, then a long shadow
    assert _thesis(beam) == []


def test_a_plateau_gives_its_middle_bin_rounded_down():
    for first, last, middle in ((5, 6, 5), (5, 7, 6), (5, 8, 6), (5, 9, 7)):
        beam = _seabed()
        beam[first : last + 1] = 180
        beam[last + 1 : last + 3] = 0
        assert _thesis(beam) == [middle]


def test_the_height_is_inclusive():
    beam = _seabed()
    beam[7:9] = 0
    beam[5] = 109
    assert _thesis(beam) == []
    beam[5] = 110
    assert _thesis(beam) == [5]


def test_the_shadow_must_lie_inside_the_beam():
    beam = _seabed()
    beam[-1] = 200  # a peak in the last bin: nothing known past it
    assert _thesis(beam) == []
    beam[-1], beam[-2] = 0, 0
    beam[-3] = 200  # the shadow is the beam's last two bins
    assert _thesis(beam) == [17]
    assert _thesis(beam, shadow_bins=3) == []


def test_ring_down_bins_are_ignored_and_read_as_zero():
    beam = np.zeros(20)
    beam[1], beam[2], beam[3:5] = 255, 150, 0  # bin 1 is ring-down; bin 2 rises from it
    assert _thesis(beam) == [2]
    assert _threshold(beam) == [2]
    # Without a ring-down bin 1 is the peak; bin 0 never is (no left neighbour, as in scipy).
    assert _thesis(beam, min_range=0.0) == [1]
    assert _thesis(np.r_[200, 0, 0, np.zeros(17)], min_range=0.0) == []


def test_min_distance_keeps_the_higher_peak_and_of_equal_ones_the_later():
    beam = _seabed()
    beam[5:10] = [200, 100, 150, 0, 0]  # peaks at 5 and 7, one echo run ending at the shadow 8-9
    assert _thesis(beam) == [5, 7]
    assert _thesis(beam, min_distance=3) == [5]
    beam[7] = 200
    assert _thesis(beam, min_distance=3) == [7]
    # Three equal peaks 2 apart: 9 goes first and removes 7; 5, 4 bins from 9, stays.
    beam = _seabed()
    beam[5:12] = [200, 100, 200, 100, 200, 0, 0]
    assert _thesis(beam, min_distance=3) == [5, 9]
    assert _thesis(beam, min_distance=5) == [9]
    # A removed peak removes nothing: 9 (255) removes 7 (200), so 5 (150), 2 bins from 7, stays.
    beam[5:12] = [150, 100, 200, 100, 255, 0, 0]
    assert _thesis(beam, min_distance=3) == [5, 9]
    assert _thesis(beam, min_distance=5) == [9]


def test_threshold_groups_split_after_gap_bins_and_report_their_first_maximum():
    beam = np.zeros(30)
    beam[1] = 255  # ring-down
    beam[5:9] = [120, 150, 150, 111]
    assert _threshold(beam) == [6]
    beam[12] = 200  # 3 bins (9-11) at or below the threshold: a new group
    assert _threshold(beam) == [6, 12]
    assert _threshold(beam, gap_bins=4) == [12]
    beam[12], beam[11] = 0, 200  # 2 bins between: the same group, now strongest at 11
    assert _threshold(beam) == [11]
    beam[:] = 110  # at the threshold is not above it
    assert _threshold(beam) == []


def test_beams_are_reported_by_beam_then_bin():
    first, second = _seabed(), _seabed()
    first[5:10] = [200, 0, 0, 200, 0]
    first[10] = 0
    second[12:15] = [130, 0, 0]
    detector = ThesisDetector(DetectorConfig(), 0.5)
    beam, bins = detector.detect(np.array([first, np.zeros(20), second], dtype=np.uint8))
    assert list(beam) == [0, 0, 2] and list(bins) == [5, 8, 12]


@pytest.mark.parametrize("shape", [(0, 100), (0, 0), (3, 0), (3, 1), (3, 2)])
def test_empty_and_tiny_batches(shape):
    for detector in (make_detector(DetectorConfig(min_range=0.0), 1.0),
                     make_detector(DetectorConfig(type="threshold", min_range=0.0, threshold=0), 1.0)):
        beam, bins = detector.detect(np.full(shape, 200, dtype=np.uint8))
        assert beam.dtype == bins.dtype == np.int64
        assert len(beam) == len(bins) == (shape[0] if isinstance(detector, ThresholdDetector) and shape[1] else 0)


def test_make_detector_picks_the_rule():
    assert type(make_detector(DetectorConfig(), 0.5)) is ThesisDetector
    assert type(make_detector(DetectorConfig(type="threshold"), 0.5)) is ThresholdDetector


def test_dense_detections_in_many_beams_all_come_back():
    # Peaks every other bin: far more detections than beams, so the kernels grow their output.
    intensity = np.tile(np.tile([0, 200], 50), (3000, 1)).astype(np.uint8)
    beam, bins = ThesisDetector(DetectorConfig(shadow_bins=1), 0.5).detect(intensity)
    assert np.array_equal(beam, np.repeat(np.arange(3000), 48))
    assert np.array_equal(bins, np.tile(np.arange(3, 99, 2), 3000))  # 99 has no shadow inside the beam
    beam, bins = ThresholdDetector(DetectorConfig(gap_bins=1), 0.5).detect(intensity)
    assert np.array_equal(beam, np.repeat(np.arange(3000), 49))
    assert np.array_equal(bins, np.tile(np.arange(3, 100, 2), 3000))


def test_a_beam_shows_open_water_as_far_as_its_echo_before_the_shadow():
    beams = np.zeros((5, 12), dtype=np.uint8)
    beams[0, 1:12] = 30  # seabed returns to the beam's end: never falls into shadow
    beams[1, 2:5] = [20, 200, 30]  # a wall at bin 3, then silence: the shadow starts at bin 5
    beams[2, 0] = 90  # an echo inside the ring-down, then shadow from bin 1: a wall right ahead
    beams[3, [1, 3, 5, 7]] = 15  # single quiet bins are not a shadow; two in a row are (bin 8)
    # beams[4]: nothing at all, not even the seabed
    config = DetectorConfig(shadow_level=0, shadow_bins=2)
    assert echo_ends(beams, config).tolist() == [12, 5, 1, 8, 0]
    # A higher shadow level: the seabed (30) stays above it, the quiet bins (15) are no echo at all.
    assert echo_ends(beams, DetectorConfig(shadow_level=20, shadow_bins=2)).tolist() == [12, 5, 1, 0, 0]
