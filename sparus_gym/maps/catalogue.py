"""The shipped maps and evaluation suites, and resolving a map spec to a map."""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sparus_gym.checks import located, show
from sparus_gym.maps.generators import FAMILIES, TRAINING_FAMILIES, generate_map, map_params
from sparus_gym.maps.io import check_mapping, load_map, load_yaml, map_from_dict, read_text
from sparus_gym.maps.model import HULL_RADIUS, Map, MapError
from sparus_gym.resources import shipped_file, shipped_names

if TYPE_CHECKING:
    from importlib.abc import Traversable

__all__ = ["Benchmark", "Suite", "load_benchmark", "load_suite", "resolve_map", "shipped_map"]

_GENERATED = (*FAMILIES, *TRAINING_FAMILIES)


def _shipped(kind: str, name: str) -> tuple[Traversable, str]:
    file = shipped_file(kind, name)
    if file is None:
        shipped = ", ".join(shipped_names(kind)) or "none"
        raise MapError(f"unknown shipped {kind[:-1]} {name!r} (shipped: {shipped})")
    return file, f"{kind}/{name}.yaml"


def _is_path(spec: str | os.PathLike[str]) -> bool:
    return not isinstance(spec, str) or spec.endswith((".yaml", ".yml")) or "/" in spec or os.sep in spec


def shipped_map(name: str) -> Map:
    """A map shipped in ``configs/maps/{name}.yaml`` (e.g. "stone-field", "breakwater")."""
    file, source = _shipped("maps", name)
    return map_from_dict(load_yaml(read_text(file, source), source), source)


def resolve_map(spec: str | os.PathLike[str]) -> Map | None:
    """The map a spec names: None for a generated family, else a YAML path or a shipped map name."""
    if spec in _GENERATED:
        return None
    return load_map(spec) if _is_path(spec) else shipped_map(str(spec))


@dataclass(frozen=True)
class Suite:
    """A fixed set of maps for evaluation: generated ones (a family, seeds, parameters) or map files.

    Attributes:
        name: Suite name.
        family: Map family ("" for a suite of map files).
        seeds: Map seeds, in order.
        params: Generator parameters.
        files: Map files, in order (resolved paths), for a suite of map files.
        version: The suite's maps' version: a score holds for the version it was measured on. A
            shipped suite's version goes up whenever its maps change (a generator redrawn, seeds or
            parameters changed), so that no score of the old maps is shown under its name.
    """

    name: str
    family: str
    seeds: tuple[int, ...]
    params: dict[str, Any]
    files: tuple[str, ...] = ()
    version: int = 1

    def __len__(self) -> int:
        return len(self.files) or len(self.seeds)

    def map_file(self, index: int) -> Map | None:
        """Map ``index`` of a suite of map files (None for generated suites)."""
        return load_map(self.files[index]) if self.files else None

    def maps(self, hull_radius: float = HULL_RADIUS) -> Iterator[Map]:
        """The suite's maps for a vehicle of ``hull_radius`` [m], generated or loaded one at a time."""
        for file in self.files:
            yield load_map(file)
        for seed in self.seeds:
            yield generate_map(self.family, seed, hull_radius=hull_radius, **self.params)


def _integer(d: dict[str, Any], key: str, where: str, minimum: int) -> int:
    value = d[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise MapError(located(where, f"'{key}' must be an integer >= {minimum}, got {show(value)}"))
    return value


def _parse_suite(d: dict[str, Any], folder: Path) -> Suite:
    if "suites" in d:
        raise MapError("a benchmark (a list of suites), not a suite: evaluate its suites (load_benchmark)")
    if "maps" in d:
        return _file_suite(d, folder)
    check_mapping(d, "", ("name", "family", "seeds"), ("params", "version"))
    name, family, params = d["name"], d["family"], d.get("params") or {}
    if not isinstance(name, str) or not name.strip():
        raise MapError(f"'name' must be a non-empty string, got {show(name)}")
    if family not in _GENERATED:
        raise MapError(f"unknown family {show(family)} (valid families: {', '.join(_GENERATED)})")
    check_mapping(d["seeds"], "seeds", ("start", "count"))
    start, count = _integer(d["seeds"], "start", "seeds", 0), _integer(d["seeds"], "count", "seeds", 1)
    if not isinstance(params, dict):
        raise MapError(f"'params' must be a mapping, got {show(params)}")
    try:
        map_params(family, params)
    except ValueError as exc:
        raise MapError(f"params: {exc}") from None
    return Suite(name, family, tuple(range(start, start + count)), dict(params), version=_version(d))


def _file_suite(d: dict[str, Any], folder: Path) -> Suite:
    """A suite of map files: ``{name, maps: [paths, relative to the suite file's folder]}``."""
    check_mapping(d, "", ("name", "maps"), ("version",))
    name, maps = d["name"], d["maps"]
    if not isinstance(name, str) or not name.strip():
        raise MapError(f"'name' must be a non-empty string, got {show(name)}")
    if not isinstance(maps, list) or not maps or not all(isinstance(m, str) and m for m in maps):
        raise MapError(f"'maps' must be a non-empty list of map file paths, got {show(maps)}")
    files = tuple(str(folder / m) for m in maps)
    for file in files:
        load_map(file)  # a bad map fails now, named, not in the middle of an evaluation
    return Suite(name, "", (), {}, files, _version(d))


def _version(d: dict[str, Any]) -> int:
    return _integer(d, "version", "", 1) if "version" in d else 1


def _suite_file(name_or_path: str | os.PathLike[str]) -> dict[str, Any]:
    if _is_path(name_or_path):
        file: Traversable = Path(name_or_path)
        source = os.fspath(name_or_path)
    else:
        file, source = _shipped("suites", str(name_or_path))
    return load_yaml(read_text(file, source), source) | {"__source__": source}


@dataclass(frozen=True)
class Benchmark:
    """Suites scored together: ``sparus-gym evaluate --suite <benchmark>`` runs each and averages them.

    Attributes:
        name: Benchmark name.
        suites: The suites, shipped names or paths, in order.
    """

    name: str
    suites: tuple[str, ...]


def load_benchmark(name_or_path: str | os.PathLike[str]) -> Benchmark | None:
    """The benchmark a suite spec names (a file ``{name, suites: [...]}``), or None for a single suite.

    Raises:
        MapError: Unknown name, unreadable file, or a malformed benchmark or one of its suites.
    """
    data = _suite_file(name_or_path)
    source = data.pop("__source__")
    if "suites" not in data:
        return None
    try:
        check_mapping(data, "", ("name", "suites"))
        name, suites = data["name"], data["suites"]
        if not isinstance(name, str) or not name.strip():
            raise MapError(f"'name' must be a non-empty string, got {show(name)}")
        if not isinstance(suites, list) or not suites or not all(isinstance(x, str) for x in suites):
            raise MapError(f"'suites' must be a non-empty list of suite names or paths, got {show(suites)}")
        for suite in suites:
            load_suite(suite)
    except MapError as exc:
        raise MapError(f"{source}: {exc}") from None
    return Benchmark(name, tuple(suites))


def load_suite(name_or_path: str | os.PathLike[str]) -> Suite:
    """An evaluation suite: a shipped name (e.g. "rocks-eval") or a YAML path.

    The file holds ``{name, family, seeds: {start, count}, params}``.

    Raises:
        MapError: Unknown name, unreadable file or malformed suite.
    """
    data = _suite_file(name_or_path)
    source = data.pop("__source__")
    try:
        return _parse_suite(data, Path(source).parent)
    except MapError as exc:
        raise MapError(f"{source}: {exc}") from None
