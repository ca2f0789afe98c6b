"""Tests of the training-only ``composed`` family: parameters, feasibility, diversity, its suite, and that
the benchmark's families and the env's default draw are untouched by it."""

from __future__ import annotations

import collections
import hashlib
import itertools
import math
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pymunk
import pytest
import yaml
from test_maps import hull_space

import sparus_gym  # noqa: F401 (registers the env)
from sparus_gym.config import ConfigError
from sparus_gym.maps import (
    FAMILIES,
    HULL_RADIUS,
    TRAINING_FAMILIES,
    VALIDATION_SEED_RANGE,
    Circle,
    ComposedParams,
    Map,
    Polygon,
    generate_map,
    generators,
    is_feasible,
    load_benchmark,
    load_map,
    load_suite,
    paths,
    save_map,
    shortest_path,
)
from sparus_gym.maps.model import MapError
from sparus_gym.maps.polygon import distance
from sparus_gym.resources import shipped_names

SEEDS = range(20)


@pytest.fixture(scope="module")
def maps() -> list[Map]:
    """The composed maps of SEEDS, made once for the tests that only read them."""
    return [generate_map("composed", seed) for seed in SEEDS]


@pytest.fixture(autouse=True)
def fresh_caches() -> Iterator[None]:
    generators._cached_map.cache_clear()
    paths._cached_route.cache_clear()
    yield
    generators._cached_map.cache_clear()
    paths._cached_route.cache_clear()



def swept(space: pymunk.Space, a: Any, b: Any, radius: float) -> bool:
    """Whether a disc of ``radius`` moved from ``a`` to ``b`` touches an obstacle of ``space``."""
    return space.segment_query_first(tuple(a), tuple(b), radius, pymunk.ShapeFilter()) is not None


def is_slab(o: Circle | Polygon) -> bool:
    """A solid wall: a rectangle (a blob's hull of 5-9 jittered points is never one)."""
    if not isinstance(o, Polygon) or len(o.points) != 4:
        return False
    p = np.array(o.points)
    edges = np.roll(p, -1, axis=0) - p
    return bool(np.all(np.abs(np.einsum("ij,ij->i", edges, np.roll(edges, -1, axis=0))) < 1e-2))


def test_composed_is_for_training_only() -> None:
    assert FAMILIES == ("rocks", "columns", "traps", "currents", "clutter", "decoys")
    assert TRAINING_FAMILIES == ("composed",)
    suites = shipped_names("suites")
    assert "composed-val" in suites and "composed-eval" not in suites
    for name in ("benchmark", "validation"):
        benchmark = load_benchmark(name)
        assert benchmark is not None and not any(s.startswith("composed") for s in benchmark.suites)


def test_composed_parameters_are_validated(tmp_path: Path) -> None:
    cases: list[tuple[dict[str, Any], str]] = [
        ({"elements": [0, 3]}, "elements must be whole numbers 1 <= low"),
        ({"elements": [2.5, 3]}, "elements must be whole numbers"),
        ({"kind_weights": [0, 0, 0]}, r"kind_weights \(wall, piles, rocks\) must be >= 0 and not all 0"),
        ({"kind_weights": [1, -1, 1]}, "kind_weights"),
        ({"kind_weights": [1, 1]}, "kind_weights must be a list of 3 finite numbers"),
        ({"angle": [-100, 0]}, "angle must satisfy -90 <= low <= high <= 90"),
        ({"length": [10, 5]}, "length must satisfy 0 < low <= high"),
        ({"wall_turn": [0, 200]}, "wall_turn must satisfy 0 <= low <= high <= 180"),
        ({"solid_walls": 1.5}, r"solid_walls must be in \[0, 1\]"),
        ({"pile_gap": [0, 1]}, "pile_gap must satisfy 0 < low"),
        ({"openings": [-1, 2]}, "openings must be whole numbers 0 <= low"),
        ({"opening_width": [1.0, 4.0]}, r"opening_width must satisfy 2 \* clearance = 1.2 < low"),
        ({"cluster_aspect": [0.5, 1.5]}, "cluster_aspect must satisfy 0 < low <= high <= 1"),
        ({"cluster_rocks": [0, 4]}, "cluster_rocks must be whole numbers 1 <= low"),
        ({"height": [1.0, 8.0]}, r"height must satisfy 4.135 < low <= high \(collidable\)"),
        ({"current_fraction": -0.1}, r"current_fraction must be in \[0, 1\]"),
        ({"current_speed": [0.3, 1.2]}, "current_speed must satisfy 0 <= low <= high < 1 m/s"),
        ({"offset": -1.0}, "offset must be >= 0"),
        ({"band": [50, 20]}, "band must satisfy"),  # an inherited rocks parameter
        ({"lenght": [5, 10]}, r"unknown composed parameter 'lenght'.*length"),
    ]
    for params, problem in cases:
        with pytest.raises(ValueError, match=problem):
            generate_map("composed", 1, **params)
    with pytest.raises(ValueError, match="ComposedParams: offset"):
        ComposedParams(offset=-2.0)
    # A suite of composed maps is validated as any other.
    path = tmp_path / "suite.yaml"
    for family, params, problem in (("composd", {}, "unknown family 'composd' (valid families: rocks, "),
                                    ("composed", {"openings": [0, 1.5]}, "params: ComposedParams: openings")):
        path.write_text(yaml.safe_dump({"name": "x", "family": family, "seeds": {"start": 0, "count": 1},
                                        "params": params}))
        with pytest.raises(MapError, match=re.escape(problem)):
            load_suite(path)


def test_composed_maps_are_feasible_for_the_hull_with_the_straight_line_blocked(maps: list[Map]) -> None:
    hits = 0
    for m in maps:
        assert is_feasible(m)
        space = hull_space(m)
        start, goal = (m.start.x, m.start.y), (m.goal.x, m.goal.y)
        # Blocked: the straight line passes within the feasibility clearance of a collidable obstacle,
        # most often right into one.
        assert swept(space, start, goal, 0.6)
        hits += swept(space, start, goal, HULL_RADIUS)
        # Feasible, checked apart from the generator's grid: the hull swept along the shortest path's
        # waypoints, from the start to the goal circle, touches nothing.
        path = shortest_path(m)
        assert math.dist(path[0], start) < 0.5 and math.dist(path[-1], goal) <= m.goal.radius
        assert not any(swept(space, a, b, HULL_RADIUS) for a, b in itertools.pairwise(path))
        # Nothing within the keep-out of the start and the goal (but for the rounding to millimetres).
        assert min(distance(x, y, o) for o in m.obstacles for x, y in (start, goal)) >= 5.0 - 2e-3
    assert hits >= 0.8 * len(maps)


def test_composed_maps_are_reproducible_per_seed_distinct_and_saved_exactly(maps: list[Map], tmp_path: Path) -> None:
    again = [generate_map("composed", seed) for seed in SEEDS[:8]]  # the cache was cleared since
    assert again == maps[:8] and all(a is not b for a, b in zip(again, maps, strict=False))
    assert len({m.obstacles for m in maps}) == len(maps)
    assert all(m.name == f"composed-{s}" for m, s in zip(maps, SEEDS, strict=True))
    for k, m in enumerate(maps[:4]):  # slabs, piles, blobs and currents survive the YAML
        save_map(m, tmp_path / f"{k}.yaml")
        assert load_map(tmp_path / f"{k}.yaml") == m


def test_composed_maps_are_diverse(monkeypatch: pytest.MonkeyPatch) -> None:
    drawn: list[list[str]] = []  # each draw's elements, rejected draws too
    params, draw = generators._FAMILIES["composed"]

    def each_draw(*args: Any) -> Any:
        drawn.append([])
        return draw(*args)

    monkeypatch.setitem(generators._FAMILIES, "composed", (params, each_draw))
    for kind, make in generators._ELEMENTS.items():
        def spy(*args: Any, kind: str = kind, make: Any = make) -> Any:
            drawn[-1].append(kind)
            return make(*args)
        monkeypatch.setitem(generators._ELEMENTS, kind, spy)
    slabs, piles, angles, currents = 0, 0, set(), 0
    for seed in SEEDS:
        m = generate_map("composed", seed)
        currents += m.current is not None
        for o in m.obstacles:
            if isinstance(o, Polygon) and is_slab(o):
                slabs += 1
                (ax, ay), (bx, by) = o.points[:2]
                angles.add(int(math.degrees(math.atan2(by - ay, bx - ax)) % 180 // 30))
            piles += isinstance(o, Circle)
    per_map = collections.Counter(len(d) for d in drawn)
    kinds = collections.Counter(k for d in drawn for k in d)
    assert set(kinds) == {"wall", "piles", "rocks"} and min(kinds.values()) >= 0.15 * sum(kinds.values())
    assert min(per_map) == 2 and max(per_map) == 5 and len(per_map) == 4  # 2-5 elements per draw
    assert slabs >= 5 and piles >= 20 and len(angles) >= 4  # solid walls at many angles, rows of piles
    assert 2 <= currents <= 12  # 30 % of maps carry a current of their own
    # Weights pick the kinds: piles only leaves no slab, and circles are all there is besides the rocks.
    only_piles = generate_map("composed", 3, kind_weights=[0, 1, 0]).obstacles
    assert not any(is_slab(o) for o in only_piles) and any(isinstance(o, Circle) for o in only_piles)


def test_composed_val_is_disjoint_from_every_other_suite() -> None:
    suite = load_suite("composed-val")
    assert suite.family == "composed" and suite.params == {} and len(set(suite.seeds)) == 50
    assert all(VALIDATION_SEED_RANGE[0] <= s < VALIDATION_SEED_RANGE[1] for s in suite.seeds)
    others = {s for name in shipped_names("suites") if name != "composed-val" and load_benchmark(name) is None
              for s in load_suite(name).seeds}
    assert not others & set(suite.seeds)
    # Its maps are pinned with the other suites' (tests/test_maps.py, SUITE_DIGESTS).
    assert next(suite.maps()) == generate_map("composed", 1_050_000_000)


def default_maps(n: int, **kwargs: Any) -> str:
    env = gym.make("SparusMSIS-v0", **kwargs)
    digest = hashlib.sha256()
    for seed in range(n):
        env.reset(seed=seed)
        digest.update(repr(env.unwrapped.map).encode())  # type: ignore[attr-defined]
    env.close()
    return digest.hexdigest()[:16]


def test_the_env_s_default_draw_is_unchanged_and_composed_is_opt_in() -> None:
    # The maps of 20 resets of the default env and of a weighted one, as before the composed family.
    assert default_maps(20) == "7e7f925102684ef1"
    assert default_maps(20, map_weights={"columns": 3}) == "a8eab5392493332c"
    assert default_maps(20, map_weights={"columns": 3, "composed": 0}) == "a8eab5392493332c"
    env = gym.make("SparusMSIS-v0", map_weights={"composed": 6})
    names = []
    for seed in range(20):
        env.reset(seed=seed)
        names.append(env.unwrapped.map.name.split("-")[0])  # type: ignore[attr-defined]
    assert names.count("composed") >= 5 and len(set(names)) >= 3
    env = gym.make("SparusMSIS-v0", map="composed")
    env.reset(seed=0)
    assert env.unwrapped.map.name.startswith("composed-")  # type: ignore[attr-defined]
    with pytest.raises(ConfigError, match="unknown family name 'composd'"):
        gym.make("SparusMSIS-v0", map_weights={"composd": 1})
