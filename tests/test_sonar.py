"""MSIS sonar and detectors against the geometry of hand-placed targets."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from sparus_gym.config import DetectorConfig, SonarConfig
from sparus_gym.envs.sparus_msis import SparusMSISEnv
from sparus_gym.maps import HULL_RADIUS, Circle, Current, Goal, Map, Start, make_polygon
from sparus_gym.sim.detector import ThesisDetector, ThresholdDetector
from sparus_gym.sim.raycast import ObstacleBatch, ObstacleSet
from sparus_gym.sim.sonar import PingSchedule, QuantileTable, Sonar

ALTITUDE = 4.0
MODELS = ("thesis", "physical")


def world(*obstacles, altitude=ALTITUDE) -> Map:
    return Map(
        name="sonar-test",
        size=(200.0, 200.0),
        altitude=altitude,
        start=Start(100.0, 100.0, 0.0),
        goal=Goal(190.0, 190.0, 2.0),
        obstacles=tuple(obstacles),
        current=Current(0.0, 0.0),
    )


def batch_of(m: Map) -> ObstacleBatch:
    obstacles = ObstacleBatch(1)
    obstacles.set(0, ObstacleSet(m, HULL_RADIUS))
    return obstacles


class OneWorld:
    """The sonar of a batch of one env, over the map ``m``."""

    def __init__(self, config: SonarConfig, m: Map) -> None:
        self.sonar = Sonar(config)
        self.sonar.set_altitude(0, m.altitude)
        self.obstacles = batch_of(m)
        self.config, self.centres = config, self.sonar.centres

    def ping(self, origins: np.ndarray, bearings: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        n = len(bearings)
        uniforms = rng.random((1, n, 2, self.config.bins))
        return self.sonar.ping(self.obstacles, np.zeros(n, dtype=np.int64), origins, bearings, uniforms, np.arange(n))


def sonar_for(m: Map, model: str, **kw) -> OneWorld:
    return OneWorld(SonarConfig(intensity_model=model, **kw), m)


def take(schedule: PingSchedule, until: float) -> tuple[np.ndarray, np.ndarray]:
    """Ping times and head positions of the one sonar of ``schedule``."""
    _, times, index, _ = schedule.take(np.array([until]))
    return times, index


def ping(sonar: OneWorld, bearing: float, origin=(100.0, 100.0), seed=0) -> np.ndarray:
    return sonar.ping(np.array([origin]), np.array([bearing]), np.random.default_rng(seed))[0]


def column_at(rng_m: float, bearing_deg: float, radius: float = 0.6, height: float = 10.0) -> Circle:
    b = math.radians(bearing_deg)
    d = rng_m + radius  # rng_m is the range to the column's face
    return Circle(100.0 + d * math.cos(b), 100.0 + d * math.sin(b), radius, height)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("face, bearing, radius", [(9.0, 19.8, 0.6), (15.0, -34.2, 0.6), (30.0, 5.4, 1.0)])
def test_column_peak_in_the_right_bin_and_beam_with_a_shadow(model, face, bearing, radius):
    # Columns at head positions of the default sector, wide enough to fill the 3° beam.
    sonar = sonar_for(world(column_at(face, bearing, radius)), model)
    bearings = np.radians(np.arange(-59.4, 59.41, 1.8))
    image = sonar.ping(np.tile([100.0, 100.0], (len(bearings), 1)), bearings, np.random.default_rng(0))
    brightest, bin_ = np.unravel_index(np.argmax(image), image.shape)
    beam = int(np.argmin(np.abs(np.degrees(bearings) - bearing)))  # the head position nearest the column
    assert abs(brightest - beam) <= 1
    # The face at `face` m: the tall column returns from face to face / cos(20°) (the vertical fan).
    assert abs(bin_ - int(face / sonar.config.bin_length)) <= 1
    assert image[beam, bin_ - 1 : bin_ + 2].max() >= 110
    # Shadow: the column fills the beam nearest it (0.5–1.6 m wide here), so the bins behind
    # read nothing, where the open beams a few steps away show seabed at these ranges.
    behind = slice(bin_ + 4, bin_ + 12)
    assert image[beam, behind].max() <= (20 if model == "physical" else 0)
    # Beyond the seabed onset (11.7 m) the open beams nearby show seabed where this one is in shadow;
    # at 30 m the physical model's seabed (7.6° grazing) is too faint to tell from the noise floor.
    if face > 12.0 and (model == "thesis" or face < 25.0):
        assert image[beam + 5, behind].mean() > image[beam, behind].mean() + 10


@pytest.mark.parametrize("altitude", [2.0, 4.0, 8.0])
def test_first_seabed_return_where_the_geometry_says(altitude):
    sonar = sonar_for(world(altitude=altitude), "thesis")
    beam = ping(sonar, 0.3)
    first = np.flatnonzero(beam)[0]
    onset = altitude / math.sin(math.radians(20.0))  # lower edge of the 40° vertical aperture
    assert first == int(onset / sonar.config.bin_length)
    # Thesis intensity of the seabed is 255 sin(grazing) = 255 altitude / r: 87 at the onset.
    r = sonar.centres[first + 4]
    assert beam[first + 4] == pytest.approx(255 * altitude / r, abs=2)


def test_physical_seabed_falls_with_range_and_noise_floor_grows():
    sonar = sonar_for(world(), "physical")
    image = sonar.ping(np.tile([100.0, 100.0], (400, 1)), np.zeros(400), np.random.default_rng(3)).astype(float)
    mean = image.mean(axis=0)
    first = int(ALTITUDE / math.sin(math.radians(20.0)) / 0.5)
    assert mean[:first].max() == 0.0  # water column: no echo, the noise floor is below AD-low here
    assert mean[first + 1] > mean[first + 20] > 0  # grazing-angle fall-off of the seabed
    # Beyond the seabed band the noise floor, amplified by the time-varied gain, rises with range.
    assert mean[-5:].mean() > mean[70:75].mean() > 0


@pytest.mark.parametrize("model", MODELS)
def test_low_rock_is_seen(model):
    rock = make_polygon([(112.0, 98.0), (114.0, 98.0), (114.0, 102.0), (112.0, 102.0)], height=2.0)
    m = world(rock)
    assert not m.collidable(rock, HULL_RADIUS)
    beam = ping(sonar_for(m, model), 0.0)
    face_bin = int(12.0 / 0.5)
    assert beam[face_bin - 1 : face_bin + 2].max() >= 110
    detector = ThesisDetector(DetectorConfig(), 0.5)
    _, bins = detector.detect(beam[None])
    assert np.any(np.abs(bins - face_bin) <= 1)


def test_partial_shadow_hides_a_thin_column_from_the_thesis_rule_in_seabed_clutter():
    # A 0.5 m column at 20 m fills half of a 1 m wide beam: the thesis model still sees seabed behind
    # it through the open half, so the peak is not followed by a shadow — the rule's blind spot.
    sonar = sonar_for(world(column_at(20.0, 0.0, radius=0.25)), "thesis")
    beam = ping(sonar, 0.0)
    assert beam[40] >= 110
    assert len(ThesisDetector(DetectorConfig(), 0.5).detect(beam[None])[0]) == 0
    assert len(ThresholdDetector(DetectorConfig(), 0.5).detect(beam[None])[0]) == 1


@pytest.mark.parametrize("model", MODELS)
def test_detectors_find_the_column_in_both_models(model):
    face = 9.0
    sonar = sonar_for(world(column_at(face, 0.0)), model)
    beam = ping(sonar, 0.0)[None]
    for detector in (ThesisDetector(DetectorConfig(), 0.5), ThresholdDetector(DetectorConfig(), 0.5)):
        _beams, bins = detector.detect(beam)
        assert len(bins) == 1
        assert abs(sonar.centres[bins[0]] - face) <= 0.75


@pytest.mark.parametrize("model, altitude", [("thesis", 0.5), ("thesis", 4.0), ("thesis", 20.0), ("physical", 2.0),
                                             ("physical", 4.0), ("physical", 10.0)])
def test_open_water_gives_no_detections(model, altitude):
    # Seabed clutter stays under the 110 threshold: in the thesis model it peaks at 255 sin(20°) = 87
    # whatever the altitude; in the physical model it grows as the altitude shrinks (the onset comes
    # closer and fills more of the beam) and stays below 110 from 2 m up — the documented rule.
    sonar = sonar_for(world(altitude=altitude), model)
    image = sonar.ping(np.tile([100.0, 100.0], (500, 1)), np.linspace(-3, 3, 500), np.random.default_rng(7))
    for detector in (ThesisDetector(DetectorConfig(), 0.5), ThresholdDetector(DetectorConfig(), 0.5)):
        assert len(detector.detect(image)[0]) == 0


def test_thin_column_anywhere_in_the_beam_at_full_range_is_never_missed():
    config = SonarConfig(intensity_model="thesis")
    half = math.radians(config.beam_width) / 2
    for offset in np.linspace(-half, half, 41):
        d = 49.0
        col = Circle(100.0 + d * math.cos(offset), 100.0 + d * math.sin(offset), 0.25, 10.0)
        beam = ping(sonar_for(world(col), "thesis"), 0.0)
        assert beam[96:99].max() > 0, f"column at {math.degrees(offset):.2f} deg missed"


def test_ping_period_and_sweep_time_follow_the_range():
    for rng_m in (30.0, 50.0):
        config = SonarConfig(range=rng_m)
        period = 1.1 * 2 * rng_m / 1500 + 0.00025
        assert config.ping_period == pytest.approx(period)
        schedule = PingSchedule(config)
        times, index = take(schedule, 10.0)
        assert len(times) == math.floor(10.0 / period) + 1
        assert np.allclose(np.diff(times), period)
        # Ping-pong over 67 head positions: one sweep from limit to limit takes 66 periods.
        limits = np.flatnonzero((index == 0) | (index == len(schedule.head_positions) - 1))
        assert np.all(np.diff(limits) == 66)
    assert SonarConfig().ping_period * 66 == pytest.approx(4.856, abs=1e-3)


def test_env_pings_on_the_sonar_clock_not_the_agent_clock():
    env = SparusMSISEnv(map="breakwater")
    env.reset(seed=0)
    for _ in range(20):  # 10 s
        env.step(np.zeros(2))
    assert env.sim.schedule.next_ping[0] == math.floor(10.0 / env.config.sonar.ping_period) + 1
    assert len(env.sim.last_pings) in (6, 7)
    assert np.all(np.diff(env.sim.last_pings.time) > 0)


def test_continuous_scan_and_step_validation():
    config = SonarConfig(scan="continuous", step=0.9)
    assert len(config.head_positions) == 400
    schedule = PingSchedule(config)
    assert [schedule.index(k) for k in (0, 399, 400)] == [0, 399, 0]
    _, index = take(schedule, 399.5 * config.ping_period)
    assert len(index) == 400 and index[0] == 0 and index[-1] == 399
    _, index = take(schedule, 400.5 * config.ping_period)
    assert index.tolist() == [0]
    with pytest.raises(ValueError, match="does not divide"):
        SonarConfig(sector=(-60.0, 60.0), step=1.8)
    with pytest.raises(ValueError, match="bins"):
        SonarConfig(bins=0)
    with pytest.raises(ValueError, match="range"):
        SonarConfig(range=-5.0)


@pytest.mark.parametrize("family", ["rocks", "columns"])
def test_ray_casting_matches_pymunk_segment_queries(family):
    import pymunk

    from sparus_gym.maps import generate_map

    m = generate_map(family, 12)
    space = pymunk.Space()
    for ob in m.obstacles:
        parts = [ob] if isinstance(ob, Circle) else ob.parts
        for p in parts:
            shape = pymunk.Circle(space.static_body, p.radius, (p.x, p.y)) if isinstance(p, Circle) else None
            space.add(shape if shape is not None else pymunk.Poly(space.static_body, p))
    obstacles = batch_of(m)
    offsets = np.radians(np.linspace(-1.5, 1.5, 7))
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(60):
        origin = np.array([rng.uniform(5, 115), rng.uniform(5, 55)])
        origins = origin + np.cumsum(rng.normal(0, 0.07, (7, 2)), axis=0)
        bearings = rng.uniform(-np.pi, np.pi) + 0.0314 * np.arange(7)
        k = len(offsets)
        angles = (bearings[:, None] + offsets).ravel()
        hits = obstacles.cast(np.zeros(7 * k, dtype=np.int64), np.repeat(origins[:, 0], k), np.repeat(origins[:, 1], k),
                              angles, 50.0)
        for ray in range(49):
            p, k = divmod(ray, 7)
            a = bearings[p] + offsets[k]
            end = origins[p] + 50.0 * np.array([math.cos(a), math.sin(a)])
            expected = sorted(h.alpha * 50.0 for h in space.segment_query(tuple(origins[p]), tuple(end), 0.0,
                                                                          pymunk.ShapeFilter()))
            got = hits.t_in[hits.ray == ray].tolist()
            assert got == pytest.approx(expected, abs=1e-6)
            checked += len(expected)
    assert checked > 100


@pytest.mark.parametrize("table, dist", [(QuantileTable.speckle(4.0), stats.gamma(4.0, scale=0.25)),
                                          (QuantileTable.speckle(1.0), stats.expon()),
                                          (QuantileTable.exponential(), stats.expon())])
def test_tabulated_draws_follow_their_distribution(table, dist):
    u = np.random.default_rng(0).random(200_000)
    draws = table(u)
    assert stats.kstest(draws, dist.cdf).pvalue > 0.01
    assert draws.mean() == pytest.approx(dist.mean(), rel=0.01) and draws.var() == pytest.approx(dist.var(), rel=0.03)
    # Quantiles from the bulk to deep in both tails, against scipy's.
    q = np.array([2.0**-38, 1e-6, 1e-3, 0.01, 0.25, 0.5, 0.75, 0.99, 1 - 1e-3, 1 - 1e-6, 1 - 2.0**-38])
    assert table(q) == pytest.approx(dist.ppf(q), rel=1e-3)


def _spurious_pings(model: str, rate: float, n: int = 3000, **kw) -> tuple[OneWorld, np.ndarray, np.ndarray]:
    """``n`` pings dead ahead over the open seabed at 4 m altitude with spurious echoes at ``rate``, and
    the draws that placed them."""
    w = sonar_for(world(), model, spurious_rate=rate, **kw)
    rng = np.random.default_rng(11)
    uniforms, spurious = rng.random((1, n, 2, w.config.bins)), rng.random((1, n, 2))
    image = w.sonar.ping(w.obstacles, np.zeros(n, dtype=np.int64), np.tile([100.0, 100.0], (n, 1)), np.zeros(n),
                         uniforms, np.arange(n), spurious)
    return w, image, spurious[0]


@pytest.mark.parametrize("model", MODELS)
def test_spurious_echoes_come_at_the_configured_rate_per_beam_and_nowhere_else(model):
    rate, n = 0.06, 3000
    _, clean, _ = _spurious_pings(model, 0.0, n)
    w, image, draws = _spurious_pings(model, rate, n)
    changed = (image != clean).any(axis=1)
    assert np.array_equal(changed, draws[:, 0] < rate)  # the beams whose draw fell under the rate, exactly
    assert changed.mean() == pytest.approx(rate, abs=4 * math.sqrt(rate * (1 - rate) / n))
    # Each lies where its second draw put it, 1 m long, as bright as a rock face.
    near = w.config.range_min + draws[:, 1] * (w.config.range - w.config.spurious_length - w.config.range_min)
    for p in np.flatnonzero(changed):
        bins = np.flatnonzero(image[p] != clean[p])
        assert near[p] - w.config.bin_length <= w.centres[bins].min() <= near[p] + w.config.bin_length
        assert w.centres[bins].max() <= near[p] + w.config.spurious_length + w.config.bin_length
    brightest = np.array([image[p].max() for p in np.flatnonzero(changed)])
    assert np.mean(brightest > DetectorConfig().min_height) > 0.95


def test_the_detectors_take_spurious_echoes_for_obstacles():
    w, image, draws = _spurious_pings("physical", 1.0, 2000)
    config = w.config
    near = config.range_min + draws[:, 1] * (config.range - config.spurious_length - config.range_min)

    def found(detector) -> np.ndarray:
        beam, b = detector.detect(image)
        hit = np.zeros(len(image), dtype=bool)
        hit[beam[np.abs(w.centres[b] - near[beam] - 0.5) <= 1.0]] = True
        return hit

    # The threshold detector reports every one; the thesis's wants a shadow after the echo, which it
    # finds short of the seabed's echo (it begins at 4 m / sin 20 deg = 11.7 m).
    assert found(ThresholdDetector(DetectorConfig(), config.bin_length)).mean() > 0.98
    thesis = found(ThesisDetector(DetectorConfig(), config.bin_length))
    before_seabed = (near > DetectorConfig().min_range) & (near + config.spurious_length < 10.0)
    assert thesis[before_seabed].mean() > 0.9
    assert 0.05 < thesis.mean() < 0.9
