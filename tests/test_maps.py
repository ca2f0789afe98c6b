"""Tests of sparus_gym.maps: data model, YAML I/O, generators, rasterisation and path metrics."""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import math
import re
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pymunk
import pytest
import yaml
from scipy import ndimage
from scipy.sparse import coo_matrix

from sparus_gym.maps import (
    EVAL_SEED_RANGE,
    FAMILIES,
    HULL_RADIUS,
    TRAIN_SEED_RANGE,
    VALIDATION_SEED_RANGE,
    Circle,
    ColumnsParams,
    Current,
    Goal,
    Map,
    MapError,
    Obstacle,
    Polygon,
    Start,
    clearance_grid,
    drift_track,
    generate_columns,
    generate_map,
    generate_rocks,
    generators,
    is_feasible,
    load_benchmark,
    load_map,
    load_suite,
    make_polygon,
    map_from_dict,
    map_params,
    map_to_dict,
    paths,
    rasterize,
    resolve_map,
    save_map,
    shipped_map,
    shortest_path,
    shortest_path_length,
)
from sparus_gym.maps.grid import _grid_shape, blocked_cells
from sparus_gym.maps.paths import _route_cells, cheapest_path, connected, grid_graph, line_blocked
from sparus_gym.resources import shipped_names

SEEDS = range(10)


def clear_caches() -> None:
    generators._cached_map.cache_clear()
    paths._cached_route.cache_clear()


@pytest.fixture(autouse=True)
def fresh_caches() -> Iterator[None]:
    """Every test starts without cached maps and paths (one patches the generator's internals)."""
    clear_caches()
    yield
    clear_caches()


def shoelace(points: Any) -> float:
    p = np.asarray(points, dtype=float)
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def turn(a: Any, b: Any, c: Any) -> float:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def inside_convex(p: tuple[float, float], part: Any) -> bool:
    """Strictly inside a counter-clockwise convex polygon."""
    q = np.asarray(part)
    e = np.roll(q, -1, axis=0) - q
    return bool(np.all(e[:, 0] * (p[1] - q[:, 1]) - e[:, 1] * (p[0] - q[:, 0]) > 1e-12))


def polygons(m: Map) -> list[Polygon]:
    assert all(isinstance(o, Polygon) for o in m.obstacles)
    return [o for o in m.obstacles if isinstance(o, Polygon)]


def circles(m: Map) -> list[Circle]:
    assert all(isinstance(o, Circle) for o in m.obstacles)
    return [o for o in m.obstacles if isinstance(o, Circle)]


def empty_map(obstacles: Sequence[Obstacle] = (), size: tuple[float, float] = (120.0, 60.0), **route: Any) -> Map:
    start = route.get("start", Start(5.0, 30.0, 0.0))
    goal = route.get("goal", Goal(110.0, 30.0, 2.0))
    return Map("test", size, 4.0, start, goal, tuple(obstacles))


def rect(x0: float, y0: float, x1: float, y1: float, height: float = 10.0) -> Polygon:
    return make_polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], height)


def line_clearance(m: Map, resolution: float = 0.25) -> float:
    """Smallest clearance_grid value along the straight start→goal segment."""
    clear = clearance_grid(m, resolution)
    t = np.linspace(0.0, 1.0, 2000)
    x = m.start.x + t * (m.goal.x - m.start.x)
    y = m.start.y + t * (m.goal.y - m.start.y)
    return float(clear[(y / resolution).astype(int), (x / resolution).astype(int)].min())


# -- generators ----------------------------------------------------------------------------------


@pytest.mark.parametrize("family", FAMILIES)
def test_generated_maps_are_feasible_reproducible_and_distinct(family: str) -> None:
    generated, times = [], []
    for seed in SEEDS:
        t0 = time.perf_counter()
        m = generate_map(family, seed)
        times.append(time.perf_counter() - t0)
        assert generate_map(family, seed) == m
        assert is_feasible(m)
        # The straight route must come within the feasibility clearance of a collidable obstacle.
        assert line_clearance(m) <= 0.6
        assert m.name == f"{family}-{seed}"
        assert m.size == (120.0, 60.0) and m.altitude == 4.0
        assert m.start.x == 5.0 and abs(m.start.y - 30.0) <= 2.0 and abs(m.start.heading) <= math.radians(5.0)
        assert m.goal.x == 110.0 and abs(m.goal.y - 30.0) <= 2.0 and m.goal.radius == 2.0
        generated.append(m)
    assert len({m.obstacles for m in generated}) == len(generated)
    print(f"{family}: generation {1e3 * np.mean(times):.1f} ms mean, {1e3 * max(times):.1f} ms max")


def hull_space(m: Map) -> pymunk.Space:
    """The map's collidable obstacles as pymunk shapes."""
    space = pymunk.Space()
    for o in m.obstacles:
        if m.collidable(o):
            if isinstance(o, Circle):
                space.add(pymunk.Circle(space.static_body, o.radius, (o.x, o.y)))
            else:
                space.add(*(pymunk.Poly(space.static_body, list(part)) for part in o.parts))
    return space


def straight_route_hits(m: Map) -> bool:
    """Whether the hull, run along the straight start→goal line, touches a collidable obstacle (pymunk)."""
    space = hull_space(m)
    hit = space.segment_query_first((m.start.x, m.start.y), (m.goal.x, m.goal.y), HULL_RADIUS, pymunk.ShapeFilter())
    return hit is not None


def test_the_straight_line_of_every_rocks_eval_map_runs_into_a_rock() -> None:
    # What the README says of the suite: a vehicle that held the line would collide on every map.
    assert all(straight_route_hits(m) for m in load_suite("rocks-eval").maps())


def test_rocks_layout() -> None:
    keel = 4.0 - HULL_RADIUS
    for seed in SEEDS:
        m = generate_map("rocks", seed)
        rocks = polygons(m)
        assert all(o.parts == (o.points,) for o in rocks)
        # Blobs of one rock share its height; rock heights are continuous draws, so they tell rocks apart.
        heights = {o.height for o in rocks}
        assert 30 <= len(heights) <= 41  # 41 rocks drawn by default, minus the odd height clash
        low = sum(h < keel for h in heights) / len(heights)
        assert 0.2 <= low <= 0.4
        assert all(abs(h - keel) >= 0.249 and 0.5 <= h <= 10.0 for h in heights)
        # 30 % of the 41 rocks (12) are centred within 2 m of the start-goal line, and blobs shift a
        # rock's mean point by about 1 m at most; unbiased, only some 41 x 6 / 60 = 4 would lie within 3 m.
        means = [np.mean([p for o in rocks if o.height == h for p in o.points], axis=0) for h in heights]
        near_line = [abs(y - (m.start.y + (m.goal.y - m.start.y) * (x - 5.0) / 105.0)) <= 3.0 for x, y in means]
        assert sum(near_line) >= 10
        pts = np.array([p for o in rocks for p in o.points])
        assert pts[:, 0].min() >= 15.0 - 2.0 and pts[:, 0].max() <= 100.0 + 2.0
        for x, y in ((m.start.x, m.start.y), (m.goal.x, m.goal.y)):
            assert np.hypot(pts[:, 0] - x, pts[:, 1] - y).min() >= 5.0
        # Every blob fits in a disc of 4 m diameter, the largest rock size (plus millimetre rounding).
        assert all(np.ptp(np.array(o.points), axis=0).max() <= 4.002 for o in rocks)


def rows_of(m: Map) -> list[list[Circle]]:
    """The columns of a breakwater map grouped into its parallel rows, each sorted along the row."""
    xy = np.array([(c.x, c.y) for c in circles(m)])
    # The rows' direction: each column's nearest neighbour stands in its own row (rows are 12 m apart).
    d = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) + np.eye(len(xy)) * 1e9
    steps = xy[d.argmin(axis=1)] - xy
    steps *= np.where(steps[:, 1:] < 0, -1.0, 1.0)  # all pointing up the map
    along = steps.sum(axis=0) / np.hypot(*steps.sum(axis=0))
    normal = np.array([-along[1], along[0]])
    offset = xy @ normal
    order = np.argsort(offset)
    rows, current = [], [order[0]]
    for i, j in itertools.pairwise(order):
        if offset[j] - offset[i] > 5.0:  # rows lie 12-20 m apart; a row's jitter is 0.3 m
            rows.append(current)
            current = []
        current.append(j)
    rows.append(current)
    cols = circles(m)
    return [sorted((cols[k] for k in row), key=lambda c: np.dot((c.x, c.y), along)) for row in rows]


def surface_gaps(row: Sequence[Circle]) -> list[float]:
    return [math.hypot(b.x - a.x, b.y - a.y) - a.radius - b.radius for a, b in itertools.pairwise(row)]


def test_columns_are_1_to_3_rows_closed_but_for_staggered_openings() -> None:
    counts, angles = set(), []
    for seed in range(30):
        m = generate_map("columns", 2_000_000_000 + seed)
        rows = rows_of(m)
        counts.add(len(rows))
        assert all(c.height == 10.0 and 0.4 <= c.radius <= 0.75 for c in circles(m))
        openings = []
        for row in rows:
            gaps = surface_gaps(row)
            # Closed stretches: 0.05-0.3 m along the row (± 0.3 m of jitter across it widens a gap by
            # < 0.15 m); openings: 3-8 m, or up to a column (1.5 m) and a gap (0.3 m) more. Nothing between.
            assert all(0.05 - 2e-3 <= g <= 0.45 or 3.0 - 2e-3 <= g <= 8.0 + 1.5 + 0.3 + 0.15 for g in gaps)
            wide = [k for k, g in enumerate(gaps) if g > 1.2]
            assert len(wide) <= 3  # an opening at the map's edge shows as the row's end, not as a gap
            openings.append([0.5 * (row[k].y + row[k + 1].y) for k in wide])
            angles.append(math.degrees(math.atan2(row[-1].x - row[0].x, row[-1].y - row[0].y)))
        for mine, theirs in itertools.pairwise(openings):  # consecutive rows' openings are staggered
            assert all(abs(a - b) >= 8.0 - 1.0 for a in mine for b in theirs)
    assert counts == {1, 2, 3}
    assert min(angles) < -15.0 and max(angles) > 15.0 and all(abs(a) <= 30.5 for a in angles)


def test_columns_openings_can_lie_at_the_maps_edges() -> None:
    ends = []
    for seed in range(40):
        for row in rows_of(generate_map("columns", seed)):
            ends += [min(c.y - c.radius for c in row), 60.0 - max(c.y + c.radius for c in row)]
    # Most rows cross the whole map; some end short of an edge, where an opening lies.
    assert np.median(ends) < 1.5 and max(ends) >= 3.0


def test_traps_have_a_concave_formation_on_the_route() -> None:
    for seed in range(10):
        m = generate_map("traps", seed)
        walls = [o for o in m.obstacles if o.height >= 5.0 and (isinstance(o, Circle) or len(o.parts) == 1)]
        assert len(walls) >= 10  # at least one formation's walls
        assert line_clearance(m) <= 0.6  # the straight route is blocked
    # Some open towards the start: the straight line runs into a bay, walled on both sides where it ends.
    assert sum(line_ends_in_a_bay(generate_map("traps", s)) for s in range(20)) >= 5


def line_ends_in_a_bay(m: Map, resolution: float = 0.25) -> bool:
    """Whether the straight start→goal line's first collidable cell has walls within 8 m to both sides
    of the line, 2 m before it."""
    grid = rasterize(m, resolution)
    start, goal = np.array([m.start.x, m.start.y]), np.array([m.goal.x, m.goal.y])
    ahead = (goal - start) / np.linalg.norm(goal - start)
    side = np.array([-ahead[1], ahead[0]])

    def hit(p: np.ndarray, direction: np.ndarray, reach: float) -> float | None:
        for t in np.arange(0.0, reach, resolution / 2):
            q = p + t * direction
            i, j = int(q[1] / resolution), int(q[0] / resolution)
            if not (0 <= i < grid.shape[0] and 0 <= j < grid.shape[1]):
                return None
            if grid[i, j]:
                return t
        return None

    end = hit(start, ahead, float(np.linalg.norm(goal - start)))
    if end is None:
        return False
    inside = start + (end - 2.0) * ahead
    return hit(inside, side, 8.0) is not None and hit(inside, -side, 8.0) is not None


def test_currents_carry_a_strong_current_in_any_direction() -> None:
    currents = [generate_map("currents", s).current for s in range(40)]
    assert all(c is not None and 0.3 <= c.speed <= 0.6 for c in currents)
    directions = np.degrees([c.direction for c in currents if c is not None])
    assert directions.min() < 60.0 and directions.max() > 300.0
    m = generate_map("currents", 3)
    assert any(isinstance(o, Circle) for o in m.obstacles) and any(isinstance(o, Polygon) for o in m.obstacles)
    assert all(generate_map(f, 3).current is None for f in FAMILIES if f != "currents")


def test_the_drift_track_of_a_vehicle_heading_for_the_goal() -> None:
    start, goal = Start(0.0, 0.0, 0.0), Goal(100.0, 0.0, 2.0)
    # 0.5 m/s across the route: first step of 0.5 m at 1 m/s ahead takes 0.5 s and drifts 0.25 m to port.
    track = drift_track(start, goal, Current(0.5, math.pi / 2), 1.0)
    assert track[1] == pytest.approx([0.5, 0.25])
    # Heading for the goal, it turns into the current: the drift stays bounded and the track ends in the goal.
    assert 0.0 < track[:, 1].max() < 25.0 and math.dist(track[-1], (goal.x, goal.y)) <= goal.radius + 0.5
    # A current along the route: the surge over ground is held, so the track is the straight line.
    along = drift_track(start, goal, Current(0.5, 0.0), 1.0)
    assert np.allclose(along[:, 1], 0.0) and along[1, 0] == pytest.approx(0.5)


def test_currents_maps_block_the_drifted_track_as_well_as_the_line() -> None:
    for seed in range(10):
        m = generate_map("currents", seed)
        assert m.current is not None
        blocked = blocked_cells(m, 0.6, 0.25)
        assert line_blocked(m, blocked, 0.25)
        assert line_blocked(m, blocked, 0.25, drift_track(m.start, m.goal, m.current, 1.0))


def test_clutter_is_dense_with_passages_of_2_m_at_least() -> None:
    for seed in range(5):
        m = generate_map("clutter", seed)
        keel = m.altitude - HULL_RADIUS
        assert all(o.height > keel for o in m.obstacles)  # every rock is collidable
        # Each rock's blobs lie in its bounding disc; discs keep 2 m apart, so rocks 2 m at least.
        grid = rasterize(m, 0.1)
        labels, n = ndimage.label(grid, structure=np.ones((3, 3)))  # a rock's blobs touch diagonally too
        assert 15 * 85 * 60 / 1000 * 0.7 <= n <= 25 * 85 * 60 / 1000  # (nearly all of) 77-128 rocks placed
        gaps = ndimage.distance_transform_edt(~grid) * 0.1
        # Between two different rocks the free gap is at least 2 m (less one cell either side).
        for k in range(1, n + 1, 7):
            others = (labels > 0) & (labels != k)
            near = ndimage.distance_transform_edt(~others) * 0.1
            assert near[labels == k].min() >= 2.0 - 0.3
        assert gaps.max() > 2.0


def test_decoys_are_mostly_below_the_keel() -> None:
    low = tall = 0
    for seed in range(10):
        m = generate_map("decoys", seed)
        for o in m.obstacles:
            low += not m.collidable(o, HULL_RADIUS)
            tall += m.collidable(o, HULL_RADIUS)
        assert line_clearance(m) <= 0.6  # blocked by a tall rock: only collidable ones count
    assert 0.6 <= low / (low + tall) <= 0.8


def test_generator_parameters_are_validated() -> None:
    with pytest.raises(ValueError, match=r"unknown rocks parameter 'densty'.*density"):
        generate_map("rocks", 1, densty=3.0)
    with pytest.raises(ValueError, match="opening_width must satisfy 2 \\* clearance"):
        generate_map("columns", 1, opening_width=[1.0, 2.0])
    with pytest.raises(ValueError, match="rows must be whole numbers"):
        generate_map("columns", 1, rows=[1, 4])
    with pytest.raises(ValueError, match="rows must be whole numbers"):
        generate_map("columns", 1, rows=[1.5, 2])
    with pytest.raises(ValueError, match="row_angle"):
        generate_map("columns", 1, row_angle=[-60, 0])
    with pytest.raises(ValueError, match="traps must be whole numbers"):
        generate_map("traps", 1, traps=[0, 2])
    with pytest.raises(ValueError, match="wall_height must satisfy"):
        generate_map("traps", 1, wall_height=[1.0, 2.0])
    with pytest.raises(ValueError, match="facing_start"):
        generate_map("traps", 1, facing_start=1.5)
    with pytest.raises(ValueError, match="current_speed"):
        generate_map("currents", 1, current_speed=[0.3, 1.5])
    with pytest.raises(ValueError, match="passage must be > 2 \\* clearance"):
        generate_map("clutter", 1, passage=1.0)
    with pytest.raises(ValueError, match="density must satisfy"):
        generate_map("clutter", 1, density=[20, 10])
    with pytest.raises(ValueError, match="unknown decoys parameter 'lowfraction'"):
        generate_map("decoys", 1, lowfraction=0.5)
    with pytest.raises(ValueError, match="low_fraction"):
        generate_map("rocks", 1, low_fraction=1.0)
    with pytest.raises(ValueError, match="density must be a finite number"):
        generate_map("rocks", 1, density="many")
    with pytest.raises(ValueError, match="unknown map family 'volcano'"):
        generate_map("volcano", 1)
    with pytest.raises(ValueError, match="seed"):
        generate_map("rocks", -1)
    # Lists from YAML are accepted for tuple parameters.
    small = generate_map("rocks", 1, rock_size=[0.5, 1.0])
    assert max(np.ptp(np.array(o.points), axis=0).max() for o in polygons(small)) <= 1.002


def test_generator_gives_up_after_50_draws(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[int] = []

    def never(*args: Any) -> bool:
        calls.append(1)
        return False

    monkeypatch.setattr(generators, "connected", never)
    with pytest.raises(RuntimeError, match=r"columns.*seed 7"):
        generate_map("columns", 7)
    assert len(calls) == 50


# Maps the generators make; their reprs pin every float. A family's line changes only with its maps,
# and its suites' versions with it (the changelog says when each last changed).
SEEDS = (0, 1_000_000_000, 2_000_000_000)
PINNED = {
    "984485484c0d8378": [*[("rocks", s, {}) for s in range(3)], ("rocks", 2_000_000_000, {}),
                         ("rocks", 1_000_000_000, {})],
    "ea865f1cb0a49fb0": [(f, s, {}) for f in FAMILIES if f not in ("rocks", "currents", "traps") for s in SEEDS],
    "bcf31bf932aaf164": [("traps", s, {}) for s in SEEDS],
    "af92002f1d44a0a6": [("currents", s, {}) for s in SEEDS],
    "4d08b4879f56f81b": [("composed", s, {}) for s in SEEDS],  # training only
}


@pytest.mark.parametrize("pinned", PINNED)
def test_generated_maps_are_unchanged(pinned: str) -> None:
    """Evaluation suites are defined by seeds: the generators must keep making the very same maps."""
    digest = hashlib.sha256()
    for family, seed, params in PINNED[pinned]:
        digest.update(repr(generate_map(family, seed, **params)).encode())
    assert digest.hexdigest()[:16] == pinned


#: The first two maps of each shipped suite at each of its versions. A change to a suite's maps fails
#: here until its version goes up (and a line is added): scores of the old maps then stop showing under
#: its name (``sparus-gym list agents``).
SUITE_DIGESTS = {
    ("clutter-eval", 1): "da2a096b54f6d88a", ("clutter-val", 1): "aac49cf3e641760b",
    ("columns-eval", 1): "510a627359d9872b", ("columns-val", 1): "219a19bb3f933257",
    ("composed-val", 1): "265689315ea9126e",
    ("currents-eval", 1): "2d45db72db6bab14", ("currents-val", 1): "9523770a81ed6ecb",
    ("decoys-eval", 1): "0e2ec88767cf01ce", ("decoys-val", 1): "b80596f75ef556d9",
    ("rocks-eval", 1): "d50a2a9257def367", ("rocks-val", 1): "c52ed8b6c081e68f",
    ("traps-eval", 1): "fa6d2f73dbbf0660", ("traps-val", 1): "c951aa3bc65f94c7",
    ("traps-eval", 2): "30815f739a8c7e35", ("traps-val", 2): "600f3db015d0420e",
}


@pytest.mark.parametrize("name", [n for n in shipped_names("suites") if load_benchmark(n) is None])
def test_a_shipped_suite_s_maps_are_those_of_its_version(name: str) -> None:
    suite = load_suite(name)
    digest = hashlib.sha256()
    for m in itertools.islice(suite.maps(), 2):
        digest.update(repr(m).encode())
    assert SUITE_DIGESTS.get((name, suite.version)) == digest.hexdigest()[:16], (
        f"{name} v{suite.version}: its maps changed; raise its version and pin the new digest")


def test_generation_is_reproducible_without_the_cache() -> None:
    for family in FAMILIES:
        first = generate_map(family, 11)
        clear_caches()
        again = generate_map(family, 11)
        assert again == first and again is not first
        cfg = map_params(family, {})
        assert generators._generate(family, 11, cfg, generators._FAMILIES[family][1]) == first


def test_generated_maps_are_cached_per_family_seed_and_params() -> None:
    m = generate_map("rocks", 5)
    assert generate_map("rocks", 5) is m
    assert generate_map("rocks", np.int64(5)) is m
    assert generate_rocks(5) is m
    assert generate_map("rocks", 6) != m and generate_map("rocks", 6) is generate_map("rocks", 6)
    assert generate_map("columns", 5) != m
    denser = generate_map("rocks", 5, density=9.0)
    assert denser != m and generate_map("rocks", 5, density=9.0) is denser
    # The key is the validated parameters: different spellings of one generator share an entry.
    small = generate_map("rocks", 5, rock_size=[0.5, 1])
    assert small != m and generate_map("rocks", 5, rock_size=(0.5, 1.0)) is small
    assert generate_map("columns", 5, rows=[2, 2], stagger=4) is generate_map("columns", 5, stagger=4.0, rows=(2, 2))
    assert generate_columns(5, ColumnsParams(rows=(2, 2))) is generate_map("columns", 5, rows=[2, 2])
    # Keys that equal a cached seed are still not seeds, and bad parameters still fail.
    for seed in (True, 1.0):
        generate_map("rocks", 1)
        with pytest.raises(ValueError, match="seed"):
            generate_map("rocks", seed)
    with pytest.raises(ValueError, match="rows"):
        generate_map("columns", 5, rows=2)


def test_shortest_paths_are_cached_per_map() -> None:
    m = generate_map("columns", 4)
    hits = paths._cached_route.cache_info().hits
    length = shortest_path_length(m, clearance=HULL_RADIUS)
    assert shortest_path_length(m, clearance=HULL_RADIUS) == length
    path = shortest_path(m, clearance=HULL_RADIUS)
    assert paths._cached_route.cache_info().hits == hits + 2
    assert np.hypot(*np.diff(path, axis=0).T).sum() == pytest.approx(length)
    # Another clearance is another entry; equal maps, even loaded twice, share one.
    assert shortest_path_length(m) > length
    assert shortest_path_length(shipped_map("breakwater")) == shortest_path_length(shipped_map("breakwater"))
    assert paths._cached_route.cache_info().hits == hits + 3
    # A hand-built map holding a list cannot be a key; it is measured all the same.
    assert shortest_path_length(dataclasses.replace(m, size=list(m.size)), clearance=HULL_RADIUS) == length


# -- the fast paths against the plain computations ------------------------------------------------


def reference_rasterize(
    m: Map, resolution: float, hull_radius: float = HULL_RADIUS, collidable_only: bool = True
) -> np.ndarray:
    """One shape at a time over its own window: the plain version of rasterize."""
    grid = np.zeros(_grid_shape(m, resolution), dtype=bool)
    for o in m.obstacles:
        if collidable_only and not m.collidable(o, hull_radius):
            continue
        shapes: list[Any] = [o] if isinstance(o, Circle) else list(o.parts)
        for shape in shapes:
            if isinstance(shape, Circle):
                r = shape.radius
                xmin, ymin, xmax, ymax = shape.x - r, shape.y - r, shape.x + r, shape.y + r
            else:
                xmin, ymin, xmax, ymax = (*np.min(shape, axis=0), *np.max(shape, axis=0))
            ny, nx = grid.shape
            j0, j1 = max(0, math.ceil(xmin / resolution - 0.5)), min(nx, math.floor(xmax / resolution - 0.5) + 1)
            i0, i1 = max(0, math.ceil(ymin / resolution - 0.5)), min(ny, math.floor(ymax / resolution - 0.5) + 1)
            if j0 >= j1 or i0 >= i1:
                continue
            xs = ((np.arange(j0, j1) + 0.5) * resolution)[None, :]
            ys = ((np.arange(i0, i1) + 0.5) * resolution)[:, None]
            if isinstance(shape, Circle):
                inside = (xs - shape.x) ** 2 + (ys - shape.y) ** 2 <= shape.radius**2
            else:
                p = np.asarray(shape)
                ex, ey = (np.roll(p, -1, axis=0) - p).T[..., None, None]
                px, py = p.T[..., None, None]
                inside = np.all(ex * (ys - py) - ey * (xs - px) >= 0, axis=0)
            grid[i0:i1, j0:j1] |= inside
    return grid


def reference_connected(m: Map, free: np.ndarray, resolution: float) -> bool:
    """Labels over the whole grid."""
    start, goal = _route_cells(m, free.shape, resolution)
    labels, _ = ndimage.label(free, structure=np.ones((3, 3), dtype=int))
    return bool(free.flat[start] and np.any(labels.flat[goal[free.flat[goal]]] == labels.flat[start]))


def odd_map() -> Map:
    """Shapes over the edges, a tiny circle, a concave polygon, a low one and a goal in a corner."""
    obstacles = [
        Circle(-0.3, 5.0, 0.5, 9.0),
        Circle(10.0, 10.2, 0.4, 9.0),
        Circle(5.0, 5.0, 0.01, 9.0),
        Circle(7.0, 2.0, 1.3, 9.0),
        make_polygon([(12, 1), (16, 1), (16, 5), (14, 3), (12, 5)], 9.0),
        make_polygon([(18.5, -1), (21, -1), (21, 3)], 9.0),
        make_polygon([(3, 7), (4, 7), (4, 7.2)], 1.0),
    ]
    return Map("odd", (20.0, 10.0), 4.0, Start(1.0, 5.0, 0.0), Goal(19.9, 9.95, 0.05), tuple(obstacles))


def test_fast_raster_blocked_cells_and_connectivity_match_the_plain_computations() -> None:
    for m in (generate_map("rocks", 3), generate_map("columns", 3, rows=[2, 2]), shipped_map("stone-field"), odd_map()):
        for resolution in (0.25, 0.1, 0.37):
            for hull_radius, collidable_only in ((HULL_RADIUS, True), (0.5, True), (HULL_RADIUS, False)):
                fast = rasterize(m, resolution, hull_radius, collidable_only)
                assert np.array_equal(fast, reference_rasterize(m, resolution, hull_radius, collidable_only))
            clear = clearance_grid(m, resolution)
            for clearance in (0.0, HULL_RADIUS, 0.3, 0.6, 1.0, 2.5, -1.0, 100.0, math.inf):
                blocked = blocked_cells(m, clearance, resolution)
                assert np.array_equal(blocked, clear <= clearance), (m.name, resolution, clearance)
                assert connected(m, ~blocked, resolution) == reference_connected(m, ~blocked, resolution)


def test_connectivity_in_the_box_around_blocked_cells_matches_the_whole_grid() -> None:
    rng = np.random.default_rng(0)
    ny, nx = 16, 24  # a 6 m x 4 m map at 0.25 m
    outcomes = set()
    for _ in range(400):
        (sy, gy), (sx, gx) = rng.uniform(0.1, 3.9, 2), rng.uniform(0.1, 5.9, 2)
        m = empty_map(size=(6.0, 4.0), start=Start(sx, sy, 0.0), goal=Goal(gx, gy, rng.uniform(0.05, 0.6)))
        free = np.ones((ny, nx), dtype=bool)
        i0, i1 = np.sort(rng.integers(0, ny + 1, 2))
        j0, j1 = np.sort(rng.integers(0, nx + 1, 2))
        free[i0:i1, j0:j1] = rng.random((i1 - i0, j1 - j0)) > rng.uniform(0.2, 0.7)
        want = reference_connected(m, free, 0.25)
        assert connected(m, free, 0.25) == want
        outcomes.add(want)
    assert outcomes == {True, False}


def reference_graph(free: np.ndarray, resolution: float, weight: np.ndarray | None = None) -> Any:
    """The grid graph as COO triplets, converted by scipy."""
    ny, nx = free.shape
    ids = np.arange(ny * nx).reshape(ny, nx)
    rows, cols, weights = [], [], []
    for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
        src = (slice(0, ny - di), slice(max(0, -dj), nx - max(0, dj)))
        dst = (slice(di, ny), slice(max(0, dj), nx + min(0, dj)))
        both = free[src] & free[dst]
        rows.append(ids[src][both])
        cols.append(ids[dst][both])
        length = resolution * math.hypot(di, dj)
        if weight is None:
            weights.append(np.full(rows[-1].size, length))
        else:
            weights.append(length * 0.5 * (weight[src][both] + weight[dst][both]))
    shape = (ny * nx,) * 2
    return coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=shape).tocsr()


def test_grid_graph_is_the_csr_of_its_edges() -> None:
    rng = np.random.default_rng(1)
    masks = [rng.random(shape) < 0.7 for shape in ((1, 1), (1, 5), (5, 1), (2, 2), (3, 2), (2, 3), (7, 9))]
    masks.append(~blocked_cells(generate_map("rocks", 2), HULL_RADIUS, 0.25))
    for free in masks:
        weight = 1.0 + rng.uniform(0.0, 4.0, free.shape)
        for fast, plain in (
            (grid_graph(free, 0.25), reference_graph(free, 0.25)),
            (grid_graph(free, weight=weight), reference_graph(free, 1.0, weight)),
        ):
            for name in ("indptr", "indices", "data"):
                assert np.array_equal(getattr(fast, name), getattr(plain, name)), (free.shape, name)
                assert getattr(fast, name).dtype == getattr(plain, name).dtype


def test_cheapest_path_reaches_the_nearest_target() -> None:
    free = np.ones((3, 5), dtype=bool)
    free[:2, 2] = False  # a wall with a gap in the bottom row
    graph = grid_graph(free, 0.5)
    cost, nodes = cheapest_path(graph, 0, np.array([4, 14]))
    # Through the gap, the bottom-right target (14) is nearer than the top-right one (4).
    assert list(nodes) == [0, 6, 12, 13, 14] and cost == pytest.approx(0.5 * (2 * math.sqrt(2) + 2))
    assert not nodes.flags.writeable
    free[2, 2] = False
    cost, nodes = cheapest_path(grid_graph(free, 0.5), 0, np.array([4, 14]))
    assert cost == math.inf and nodes.size == 0


# -- YAML ----------------------------------------------------------------------------------------


def current_map() -> Map:
    return map_from_dict(
        {
            "name": "with-current",
            "description": "a current and a heading",
            "size": [50, 40],
            "altitude": 3,
            "start": {"x": 2, "y": 20, "heading": 33.3},
            "goal": {"x": 45, "y": 20, "radius": 1.5},
            "current": {"speed": 0.25, "direction": -120.7},
            "obstacles": [
                {"shape": "polygon", "points": [[20, 10], [24, 10], [24, 14], [22, 12], [20, 14]], "height": 5}
            ],
        }
    )


def round_trip_maps() -> list[Map]:
    generated = [generate_map(f, s) for f in ("rocks", "columns") for s in (0, 1, 2)]
    return [current_map(), shipped_map("stone-field"), shipped_map("breakwater"), *generated]


@pytest.mark.parametrize("m", round_trip_maps(), ids=lambda m: m.name)
def test_yaml_round_trip_is_exact(m: Map, tmp_path: Path) -> None:
    path = tmp_path / "map.yaml"
    save_map(m, path)
    assert load_map(path) == m
    assert map_from_dict(map_to_dict(m)) == m
    # One line each for name, size, altitude, start, goal, "obstacles:", then one per obstacle.
    assert len(path.read_text().splitlines()) == 6 + len(m.obstacles) + bool(m.description) + (m.current is not None)


def test_yaml_units() -> None:
    m = current_map()
    assert m.start.heading == pytest.approx(math.radians(33.3))
    assert m.current is not None and m.current.direction == pytest.approx(math.radians(-120.7))
    assert map_to_dict(m)["start"]["heading"] == 33.3
    assert map_to_dict(m)["current"] == {"speed": 0.25, "direction": -120.7}
    assert isinstance(m.size[0], float) and m.altitude == 3.0


BASE: dict[str, Any] = {
    "name": "x",
    "size": [120.0, 60.0],
    "altitude": 4.0,
    "start": {"x": 5.0, "y": 30.0, "heading": 0.0},
    "goal": {"x": 110.0, "y": 30.0, "radius": 2.0},
    "obstacles": [{"shape": "circle", "x": 60.0, "y": 30.0, "radius": 1.0, "height": 30.0}],
}


def with_(path: str, value: Any) -> dict[str, Any]:
    """A deep copy of BASE with the dotted ``path`` set to ``value`` (or removed if value is DROP)."""
    d = yaml.safe_load(yaml.safe_dump(BASE))
    *parents, last = path.split(".")
    node = d
    for key in parents:
        node = node[int(key)] if isinstance(node, list) else node[key]
    if value is DROP:
        del node[last]
    elif isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return d


DROP = object()
BOWTIE = {"shape": "polygon", "points": [[40, 20], [44, 24], [44, 20], [40, 24]], "height": 6.0}
BAD_MAPS = {
    "missing key": (with_("goal", DROP), "missing key 'goal'"),
    "missing nested key": (with_("start.heading", DROP), "start: missing key 'heading'"),
    "size wrong type": (with_("size", "abc"), "'size' must be a list of two positive numbers, got 'abc'"),
    "size negative": (with_("size", [120, -5]), "'size' must be a list of two positive numbers"),
    "bool is not a number": (with_("altitude", True), "'altitude' must be a finite number, got True"),
    "string number": (with_("start.x", "5"), "start: 'x' must be a finite number, got '5'"),
    "not finite": (with_("goal.radius", float("nan")), "goal: 'radius' must be a finite number, got nan"),
    "altitude zero": (with_("altitude", 0), "'altitude' must be > 0, got 0"),
    "negative radius": (with_("obstacles.0.radius", -1.0), "obstacles[0]: 'radius' must be > 0, got -1"),
    "negative height": (with_("obstacles.0.height", -2), "obstacles[0]: 'height' must be > 0, got -2"),
    "self-intersecting": (with_("obstacles.0", BOWTIE), "obstacles[0]: polygon is self-intersecting"),
    "too few points": (
        with_("obstacles.0", {"shape": "polygon", "points": [[1, 1], [2, 2]], "height": 6.0}),
        "obstacles[0]: polygon needs at least 3 points, got 2",
    ),
    "repeated point": (
        with_("obstacles.0", {"shape": "polygon", "points": [[40, 20], [44, 20], [40, 20], [40, 24]], "height": 6}),
        "obstacles[0]: polygon repeats the point (40.0, 20.0)",
    ),
    "zero area": (
        with_("obstacles.0", {"shape": "polygon", "points": [[40, 20], [42, 21], [44, 22]], "height": 6.0}),
        "obstacles[0]: polygon has zero area",
    ),
    "bad points": (
        with_("obstacles.0", {"shape": "polygon", "points": [[40, 20], [44], [40, 24]], "height": 6.0}),
        "obstacles[0]: 'points' must be a list of [x, y] pairs",
    ),
    "unknown shape": (with_("obstacles.0.shape", "cube"), "obstacles[0]: unknown shape 'cube' (valid shapes: circle"),
    "unknown top key": (with_("colour", "red"), "unknown key 'colour' (valid keys: name, size,"),
    "unknown entry key": (with_("obstacles.0.colour", "red"), "obstacles[0]: unknown key 'colour' (valid keys: shape"),
    "start inside obstacle": (
        with_("obstacles.0.x", 5.5),
        "start (5, 30) is inside (or within the hull radius of) obstacles[0]",
    ),
    "start outside map": (with_("start.x", -1.0), "start (-1, 30) lies outside the map [0, 120] x [0, 60]"),
    "goal outside map": (with_("goal.x", 130.0), "goal (130, 30) lies outside the map [0, 120] x [0, 60]"),
    "goal inside obstacle": (with_("obstacles.0.x", 110.5), "goal (110, 30) is inside obstacles[0]"),
    "obstacle off the map": (with_("obstacles.0.x", 125.0), "obstacles[0]: lies entirely outside the map"),
    "obstacles not a list": (with_("obstacles", {"a": 1}), "'obstacles' must be a list"),
    "name not a string": (with_("name", 12), "'name' must be a non-empty string, got 12"),
}


@pytest.mark.parametrize("case", BAD_MAPS, ids=list(BAD_MAPS))
def test_malformed_maps_are_rejected_naming_file_and_problem(case: str, tmp_path: Path) -> None:
    data, problem = BAD_MAPS[case]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(MapError) as info:
        load_map(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert problem in message


def test_base_of_bad_maps_is_valid(tmp_path: Path) -> None:
    path = tmp_path / "good.yaml"
    path.write_text(yaml.safe_dump(BASE))
    assert load_map(path).obstacles == (Circle(60.0, 30.0, 1.0, 30.0),)
    # Obstacles the vehicle passes over may lie under the start: only collidable ones are rejected.
    under_start = with_("obstacles.0", {**BASE["obstacles"][0], "x": 5.0, "height": 3.8})
    assert load_map_text(tmp_path, under_start).obstacles == (Circle(5.0, 30.0, 1.0, 3.8),)


def load_map_text(tmp_path: Path, data: Any) -> Map:
    path = tmp_path / "case.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_map(path)


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("name: [unclosed\nsize: 3\n", "not valid YAML"),
        ("- just\n- a list\n", "expected a YAML mapping at the top level, got list"),
        ("plain words\n", "expected a YAML mapping at the top level, got str"),
        ("", "expected a YAML mapping at the top level, got NoneType"),
    ],
)
def test_non_yaml_files_are_rejected(text: str, problem: str, tmp_path: Path) -> None:
    path = tmp_path / "notmap.yaml"
    path.write_text(text)
    with pytest.raises(MapError, match=f"^{re.escape(f'{path}: {problem}')}"):
        load_map(path)


def test_unreadable_files_are_rejected(tmp_path: Path) -> None:
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(MapError, match=f"^{re.escape(f'{binary}: not a UTF-8 text file')}"):
        load_map(binary)
    with pytest.raises(MapError, match=re.escape("missing.yaml: cannot read the file")):
        load_map(tmp_path / "missing.yaml")


# -- polygons ------------------------------------------------------------------------------------


def test_concave_l_shape_is_split_into_convex_ccw_parts() -> None:
    # Clockwise on purpose: the outline is normalised to counter-clockwise, first vertex kept.
    outline = [(0, 0), (0, 3), (1, 3), (1, 1), (4, 1), (4, 0)]
    poly = make_polygon(outline, 2.0)
    assert poly.points == ((0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (0, 3))
    assert shoelace(poly.points) == pytest.approx(6.0)  # 4 x 1 + 1 x 2
    assert len(poly.parts) == 2  # the fewest convex parts an L admits
    for part in poly.parts:
        n = len(part)
        assert all(turn(part[k - 1], part[k], part[(k + 1) % n]) >= 0 for k in range(n))  # convex
        assert shoelace(part) > 0  # counter-clockwise
    assert sum(shoelace(p) for p in poly.parts) == pytest.approx(6.0)
    # The parts tile the outline: each sample point of the L lies in exactly one part, others in none.
    # The odd y offset keeps samples off every line through two vertices, where a diagonal could run.
    for x in np.arange(0.05, 4.0, 0.1):
        for y in np.arange(0.0731, 3.0, 0.1):
            hits = sum(inside_convex((x, y), part) for part in poly.parts)
            assert hits == (1 if x < 1 or y < 1 else 0)


def test_c_shape_and_convex_polygons() -> None:
    c = make_polygon([(97, 28), (97, 32), (93, 32), (93, 31), (95.5, 31), (95.5, 29), (93, 29), (93, 28)], 6.0)
    assert len(c.parts) == 3
    assert sum(shoelace(p) for p in c.parts) == pytest.approx(16.0 - 2.5 * 2.0)
    square = make_polygon([(0, 0), (2, 0), (2, 2), (0, 2)], 1.0)
    assert square.parts == (square.points,)
    # A collinear vertex on a convex outline keeps it one part.
    assert len(make_polygon([(0, 0), (1, 0), (2, 0), (2, 2), (0, 2)], 1.0).parts) == 1


@pytest.mark.parametrize(
    ("points", "problem"),
    [
        ([(0, 0), (2, 2), (2, 0), (0, 2)], "polygon is self-intersecting"),
        ([(0, 0), (4, 0), (4, 4), (2, -1), (0, 4)], "polygon is self-intersecting"),
        ([(0, 0), (4, 0), (4, 2), (4, 1), (0, 2)], "polygon is self-intersecting"),  # folds back on an edge
        ([(0, 0), (1, 1)], "at least 3 points"),
        ([(0, 0), (1, 0), (1, 1), (1, 0)], "repeats the point (1.0, 0.0)"),
        ([(0, 0), (1, 1), (3, 3)], "zero area"),
    ],
)
def test_degenerate_polygons_are_rejected(points: list, problem: str) -> None:
    with pytest.raises(MapError) as info:
        make_polygon(points, 1.0)
    assert problem in str(info.value)


# -- rasterisation -------------------------------------------------------------------------------


def test_rasterized_circle_area_and_orientation() -> None:
    m = empty_map([Circle(30.3, 20.7, 2.0, 10.0)], size=(60.0, 40.0), start=Start(5, 5, 0), goal=Goal(55, 5, 1))
    grid = rasterize(m, 0.1)
    assert grid.shape == (400, 600)  # (ny, nx)
    assert grid.sum() * 0.01 == pytest.approx(math.pi * 4.0, rel=0.03)
    assert grid[207, 303] and not grid[303, 207]  # row index is y
    assert not grid[207, 303 + 21] and grid[207, 303 + 19]  # cell centres 2.15 m and 1.95 m east


def test_low_rocks_only_in_the_full_raster() -> None:
    keel = 4.0 - HULL_RADIUS
    low = rect(40.0, 20.0, 43.0, 24.0, height=keel - 0.1)
    m = empty_map([low])
    # A bigger hull reaches lower: with a 0.3 m radius the keel is at 3.7 m and touches the rock.
    assert not m.collidable(low) and m.collidable(low, hull_radius=0.3)
    assert not rasterize(m, 0.25).any()
    full = rasterize(m, 0.25, collidable_only=False)
    assert full.sum() * 0.25**2 == pytest.approx(12.0, rel=0.03)
    assert np.array_equal(rasterize(m, 0.25, hull_radius=0.3), full)


def test_the_hull_radius_decides_feasibility_and_the_shortest_path() -> None:
    # A wall across the map, below the default keel (3.885 m) but above that of a 0.3 m hull (3.7 m).
    m = empty_map([rect(50.0, -1.0, 52.0, 61.0, height=3.8)])
    assert is_feasible(m) and math.isfinite(shortest_path_length(m, clearance=0.3))
    assert not is_feasible(m, hull_radius=0.3)
    assert shortest_path_length(m, clearance=0.3, hull_radius=0.3) == math.inf
    assert shortest_path(m, clearance=0.3, hull_radius=0.3).shape == (0, 2)


def test_generators_take_the_hull_radius_of_the_vehicle() -> None:
    big = generate_map("rocks", 4, hull_radius=0.3)
    assert big != generate_map("rocks", 4) and big is generate_map("rocks", 4, hull_radius=0.3)
    assert is_feasible(big, hull_radius=0.3)
    # Rock heights keep their margin from the keel of the vehicle they were drawn for.
    assert all(abs(o.height - (4.0 - 0.3)) >= 0.249 for o in polygons(big))
    assert map_params("columns", {}, 0.3).hull_radius == 0.3
    with pytest.raises(ValueError, match="unknown rocks parameter 'hull_radius'"):
        map_params("rocks", {"hull_radius": 0.3})
    with pytest.raises(ValueError, match=re.escape("clearance must be >= the hull radius 0.8")):
        generate_map("columns", 1, hull_radius=0.8)
    with pytest.raises(ValueError, match=re.escape("column_height must be > altitude - hull radius = 3.6 m")):
        generate_map("columns", 1, hull_radius=0.4, column_height=3.5)


def test_partly_outside_obstacles_are_clipped() -> None:
    m = empty_map([Circle(0.0, 0.0, 2.0, 10.0)])
    assert rasterize(m, 0.1).sum() * 0.01 == pytest.approx(math.pi, rel=0.03)  # a quarter of the disc


def test_clearance_grid_distances() -> None:
    m = empty_map([Circle(10.0, 10.0, 1.0, 10.0)], size=(30.0, 20.0), start=Start(2, 2, 0), goal=Goal(28, 2, 1))
    clear = clearance_grid(m, 0.1)
    ys, xs = (np.mgrid[0:200, 0:300] + 0.5) * 0.1
    true = np.maximum(np.hypot(xs - 10.0, ys - 10.0) - 1.0, 0.0)
    assert np.all(np.abs(clear - true) <= 0.1 + 1e-9)  # within one cell
    assert np.all(clear[true == 0.0] == 0.0)
    assert np.isinf(clearance_grid(empty_map(), 0.5)).all()


# -- feasibility and paths -----------------------------------------------------------------------


def column_wall(gap: tuple[int, ...] = ()) -> Map:
    """Columns of 0.5 m radius every 1 m across the full height at x = 60, touching, minus ``gap``."""
    return empty_map([Circle(60.0, float(k), 0.5, 10.0) for k in range(61) if k not in gap])


def test_feasibility_of_walls() -> None:
    assert not is_feasible(column_wall())
    assert is_feasible(column_wall(gap=(44, 45, 46)))  # free from y = 43.5 to 46.5: 3 m
    # A 1 m gap lets the hull through but not the 0.6 m clearance disc.
    assert not is_feasible(column_wall(gap=(45,)))
    assert is_feasible(column_wall(gap=(45,)), clearance=0.3)
    assert is_feasible(empty_map())


def test_shortest_path_on_empty_map_is_the_straight_line() -> None:
    t0 = time.perf_counter()
    length = shortest_path_length(empty_map())
    elapsed = time.perf_counter() - t0
    assert length == pytest.approx(110.0 - 5.0 - 2.0, rel=0.02)
    path = shortest_path(empty_map())
    assert np.allclose(path[:, 1], 30.125)
    print(f"shortest_path_length, empty 120 m x 60 m map at 0.25 m: {1e3 * elapsed:.0f} ms")


def test_shortest_path_detours_through_a_gap() -> None:
    # A wall at x = 29.5..30.5 with a 4 m gap at y = 53..57: the route bends 45 degrees up to the gap's
    # lower corners and back down. Hand computed: |(5, 30) - (29.5, 53)| = 33.60 m, 1 m along the
    # gap, |(30.5, 53) - (55, 30)| - 1 m goal radius = 32.60 m, plus small arcs around the corners:
    # 67.2 m against 49 m straight.
    wall = [rect(29.5, -1.0, 30.5, 53.0), rect(29.5, 57.0, 30.5, 61.0)]
    m = empty_map(wall, size=(60.0, 60.0), start=Start(5.0, 30.0, 0.0), goal=Goal(55.0, 30.0, 1.0))
    length = shortest_path_length(m)
    assert length > 49.0 * 1.3
    assert length == pytest.approx(67.2, rel=0.05)
    path = shortest_path(m)
    steps = np.hypot(*np.diff(path, axis=0).T)
    assert np.all(steps <= 0.25 * math.sqrt(2) + 1e-9)
    assert steps.sum() == pytest.approx(length)
    in_wall = np.abs(path[:, 0] - 30.0) <= 0.5
    assert in_wall.any() and np.all((path[in_wall, 1] > 53.6) & (path[in_wall, 1] < 56.4))
    assert math.hypot(path[-1, 0] - 55.0, path[-1, 1] - 30.0) <= 1.0


def test_shortest_path_when_infeasible() -> None:
    assert shortest_path_length(column_wall()) == math.inf
    assert shortest_path(column_wall()).shape == (0, 2)


def test_shortest_path_on_a_generated_map_detours_a_little_and_is_found_fast() -> None:
    m = generate_map("rocks", 5)
    t0 = time.perf_counter()
    length = shortest_path_length(m, clearance=0.6)
    elapsed = time.perf_counter() - t0
    straight = math.hypot(m.goal.x - m.start.x, m.goal.y - m.start.y) - m.goal.radius
    assert straight < length < 1.2 * straight  # the straight line is blocked; a detour of a few % remains
    # One Dijkstra over the 480 x 240 grid; generous for a loaded 2-core machine (about 30 ms idle).
    assert elapsed < 2.0


# -- shipped maps and suites ---------------------------------------------------------------------


def test_shipped_maps_are_valid_and_need_avoidance() -> None:
    keel = 4.0 - HULL_RADIUS
    stones = shipped_map("stone-field")
    assert 12 <= len(stones.obstacles) <= 20
    assert any(o.height < keel for o in stones.obstacles) and any(o.height > keel for o in stones.obstacles)
    water = shipped_map("breakwater")
    assert all(isinstance(o, Circle) and o.radius == 0.6 and o.height == 10.0 for o in water.obstacles)
    for m in (stones, water):
        assert m.size == (120.0, 60.0) and m.altitude == 4.0 and (m.start.x, m.start.y) == (5.0, 30.0)
        assert is_feasible(m)
        assert line_clearance(m) == 0.0  # the straight route runs into a collidable obstacle
        assert shortest_path_length(m) > 103.0
    with pytest.raises(MapError, match=r"unknown shipped map 'reef' \(shipped: breakwater, stone-field\)"):
        shipped_map("reef")


def test_resolve_map(tmp_path: Path) -> None:
    assert resolve_map("rocks") is None and resolve_map("columns") is None
    assert resolve_map("breakwater") == shipped_map("breakwater")
    path = tmp_path / "mine.yaml"
    save_map(shipped_map("stone-field"), path)
    assert resolve_map(str(path)) == resolve_map(path) == shipped_map("stone-field")


@pytest.mark.parametrize("name", [f"{family}-eval" for family in FAMILIES])
def test_eval_suites(name: str) -> None:
    suite = load_suite(name)
    assert suite.name == name and suite.family == name.split("-")[0] and suite.params == {}
    assert len(suite.seeds) == len(set(suite.seeds)) == 100
    assert all(EVAL_SEED_RANGE[0] <= s < EVAL_SEED_RANGE[1] for s in suite.seeds)
    assert min(suite.seeds) >= TRAIN_SEED_RANGE[1]
    first = next(suite.maps())
    assert first == generate_map(suite.family, suite.seeds[0])


@pytest.mark.parametrize("name", [f"{family}-val" for family in FAMILIES])
def test_validation_suites_are_disjoint_from_training_and_evaluation(name: str) -> None:
    suite = load_suite(name)
    assert len(set(suite.seeds)) == 50
    assert all(VALIDATION_SEED_RANGE[0] <= s < VALIDATION_SEED_RANGE[1] for s in suite.seeds)
    assert TRAIN_SEED_RANGE[1] <= VALIDATION_SEED_RANGE[0] and VALIDATION_SEED_RANGE[1] <= EVAL_SEED_RANGE[0]


def test_the_benchmark_lists_every_eval_suite_and_is_validated(tmp_path: Path) -> None:
    benchmark = load_benchmark("benchmark")
    assert benchmark is not None and benchmark.suites == tuple(f"{family}-eval" for family in FAMILIES)
    validation = load_benchmark("validation")
    assert validation is not None and validation.suites == tuple(f"{family}-val" for family in FAMILIES)
    assert load_benchmark("rocks-eval") is None  # a single suite
    with pytest.raises(MapError, match=r"a benchmark .* not a suite"):
        load_suite("benchmark")
    path = tmp_path / "mine.yaml"
    for bad, problem in (({"name": "b", "suites": []}, "'suites' must be a non-empty list"),
                         ({"name": "b", "suites": ["rocks-eval", "lava-eval"]}, "unknown shipped suite 'lava-eval'"),
                         ({"name": "b", "suites": ["rocks-eval"], "extra": 1}, "unknown key 'extra'")):
        path.write_text(yaml.safe_dump(bad))
        with pytest.raises(MapError, match=f"mine.yaml: .*{problem}"):
            load_benchmark(path)


def test_suite_files_are_validated(tmp_path: Path) -> None:
    good = {"name": "mine", "family": "columns", "seeds": {"start": 5, "count": 3}, "params": {"rows": [2, 2]}}
    path = tmp_path / "suite.yaml"
    path.write_text(yaml.safe_dump(good))
    suite = load_suite(path)
    assert suite.seeds == (5, 6, 7) and suite.params == {"rows": [2, 2]}
    cases = [
        ({**good, "extra": 1}, "unknown key 'extra'"),
        ({**good, "family": "reef"}, "unknown family 'reef'"),
        ({**good, "seeds": {"start": 5}}, "seeds: missing key 'count'"),
        ({**good, "seeds": {"start": 5, "count": 0}}, "seeds: 'count' must be an integer >= 1, got 0"),
        ({**good, "params": {"row": 2}}, "params: unknown columns parameter 'row'"),
        ({**good, "params": {"rows": [1, 9]}},
         "params: ColumnsParams: rows must be whole numbers 1 <= low <= high <= 3, got (1.0, 9.0)"),
    ]
    for data, problem in cases:
        path.write_text(yaml.safe_dump(data))
        with pytest.raises(MapError) as info:
            load_suite(path)
        assert str(info.value).startswith(f"{path}: ") and problem in str(info.value)
    with pytest.raises(MapError, match="unknown shipped suite 'nope'"):
        load_suite("nope")
