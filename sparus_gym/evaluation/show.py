"""What ``sparus-gym show`` draws: a map, or the first maps of a suite, each with whether the hull can
cross it and, optionally, one sweep of the sonar from the start."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["is_suite", "one_sweep", "show"]


def show(spec: str, out: Path | None, maps: int, sonar: bool, env_config: dict[str, Any]) -> int:
    """Draw map or suite ``spec`` (its first ``maps`` maps) into ``out``; returns how many of them no
    route from start to goal clears for the hull."""
    from sparus_gym.envs.sparus_msis import SparusMSISEnv
    from sparus_gym.evaluation.episodes import Target, reset_options
    from sparus_gym.evaluation.plots import plot_map
    from sparus_gym.evaluation.report import short
    from sparus_gym.maps import load_benchmark, load_suite, resolve_map
    from sparus_gym.ticker import Ticker, on_terminal

    suite = is_suite(spec)
    if suite and load_benchmark(spec) is not None:
        raise ValueError(f"{spec} is a benchmark of several suites: show one of them")
    if suite and maps > len(loaded := load_suite(spec)):
        raise ValueError(f"suite {loaded.name} has {len(loaded)} maps; --maps {maps} asks for more")
    target = Target("suite", spec) if suite else Target("map", spec, resolve_map(spec))
    out = out or Path(f"{Path(spec).stem}.png")
    count = maps if suite else 1
    env = SparusMSISEnv(config=env_config, obs_mode="dict", **target.env_kwargs())
    hull_radius = env.config.vehicle.hull_radius
    blocked = 0
    ticker = None if on_terminal() or not suite else Ticker(f"show {short(spec)}", count, "maps")
    for k in range(count):
        env.reset(seed=k, options=reset_options(target, k))
        world_map = env.map
        assert world_map is not None
        file = out if count == 1 else out.with_name(f"{out.stem}-{k}{out.suffix or '.png'}")
        length = plot_map(world_map, file, hull_radius, one_sweep(env) if sonar else None)
        verdict = (f"feasible: shortest path {length:.1f} m" if math.isfinite(length) else
                   f"NOT feasible: no route from start to goal clears the hull (radius {hull_radius:g} m)")
        blocked += not math.isfinite(length)
        print(f"{world_map.name}: {verdict}; wrote {file}")
        if ticker is not None:
            ticker.update(k + 1)
    env.close()
    return blocked


def is_suite(spec: str) -> bool:
    """Whether ``spec`` names a suite (shipped, or a suite file: a family and seeds, or a list of maps)
    rather than a map."""
    from sparus_gym.checks import yaml_mapping
    from sparus_gym.resources import shipped_names

    if spec in shipped_names("suites"):
        return True
    path = Path(spec)
    if path.suffix not in (".yaml", ".yml") or not path.is_file():
        return False
    keys = set(yaml_mapping(path.read_text(), spec, ValueError, empty=True))
    return {"family", "seeds"} <= keys or "maps" in keys


def one_sweep(env: Any) -> dict[str, Any]:
    """The sonar's beams and detections over one sweep of the head, the vehicle holding still at the start."""
    sonar = env.config.sonar
    steps = math.ceil(len(sonar.head_positions) * sonar.ping_period / env.config.control_period)
    beams = []
    for _ in range(steps):
        obs, *_ = env.step(np.zeros(2, dtype=np.float32))
        beams.append(obs["beams"][obs["beams"][:, 4] > 0, :4])
    count = int(obs["detections_count"][0])
    rel, (x, y, yaw) = obs["detections"][:count, :2], obs["pose"]
    c, s = math.cos(yaw), math.sin(yaw)
    detections = np.column_stack([x + c * rel[:, 0] - s * rel[:, 1], y + s * rel[:, 0] + c * rel[:, 1]])
    return {"beams": np.concatenate(beams), "detections": detections}
