"""The world's true map: data model, YAML I/O, generators, rasterisation and path metrics.

Units are metres and seconds; angles are radians in memory and degrees in YAML files. The world
spans ``[0, w] x [0, h]`` over a flat seabed; the vehicle flies at the map's ``altitude`` and only
obstacles taller than its keel (``altitude - hull_radius``) are collidable, the rest pass beneath it.
Functions that depend on the hull take its radius from the caller's vehicle config; their default,
:data:`HULL_RADIUS`, is that of ``VehicleConfig()``.

Map seeds: the environment draws training map seeds from ``[0, 1_000_000_000)``
(:data:`TRAIN_SEED_RANGE`), the validation suites that pick the best model during training
(``<family>-val``) seeds in ``[1_000_000_000, 1_100_000_000)`` (:data:`VALIDATION_SEED_RANGE`),
and the evaluation suites seeds in ``[2_000_000_000, 2_100_000_000)`` (:data:`EVAL_SEED_RANGE`), so no
training episode ever sees a validation or evaluation map, and model selection never sees the test maps.

Modules: :mod:`.model` (the data model), :mod:`.polygon` (polygon geometry), :mod:`.io` (YAML),
:mod:`.grid` (rasterisation), :mod:`.paths` (connectivity and shortest paths), :mod:`.params` and
:mod:`.generators` (generated families), :mod:`.catalogue` (shipped maps and suites).
"""

from __future__ import annotations

from sparus_gym.maps.catalogue import Benchmark, Suite, load_benchmark, load_suite, resolve_map, shipped_map
from sparus_gym.maps.generators import (
    FAMILIES,
    TRAINING_FAMILIES,
    drift_track,
    generate_columns,
    generate_map,
    generate_rocks,
    map_params,
)
from sparus_gym.maps.grid import clearance_grid, rasterize
from sparus_gym.maps.io import load_map, map_from_dict, map_to_dict, save_map
from sparus_gym.maps.model import (
    EVAL_SEED_RANGE,
    HULL_RADIUS,
    TRAIN_SEED_RANGE,
    VALIDATION_SEED_RANGE,
    Circle,
    Current,
    Goal,
    Map,
    MapError,
    Obstacle,
    Polygon,
    Start,
)
from sparus_gym.maps.params import (
    ClutterParams,
    ColumnsParams,
    ComposedParams,
    CurrentsParams,
    DecoysParams,
    RocksParams,
    RouteParams,
    TrapsParams,
)
from sparus_gym.maps.paths import is_feasible, shortest_path, shortest_path_length
from sparus_gym.maps.polygon import make_polygon

__all__ = [
    "EVAL_SEED_RANGE",
    "FAMILIES",
    "HULL_RADIUS",
    "TRAINING_FAMILIES",
    "TRAIN_SEED_RANGE",
    "VALIDATION_SEED_RANGE",
    "Benchmark",
    "Circle",
    "ClutterParams",
    "ColumnsParams",
    "ComposedParams",
    "Current",
    "CurrentsParams",
    "DecoysParams",
    "Goal",
    "Map",
    "MapError",
    "Obstacle",
    "Polygon",
    "RocksParams",
    "RouteParams",
    "Start",
    "Suite",
    "TrapsParams",
    "clearance_grid",
    "drift_track",
    "generate_columns",
    "generate_map",
    "generate_rocks",
    "is_feasible",
    "load_benchmark",
    "load_map",
    "load_suite",
    "make_polygon",
    "map_from_dict",
    "map_params",
    "map_to_dict",
    "rasterize",
    "resolve_map",
    "save_map",
    "shipped_map",
    "shortest_path",
    "shortest_path_length",
]
