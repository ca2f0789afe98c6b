"""Condition factors and their severity levels: the sea and the sensors harder than the env's defaults.

Three factors, each with levels 1–5 above the defaults (level 0): ``current`` (a stronger, more variable
and veering current), ``navigation`` (more dead-reckoning drift, DVL bottom-lock dropouts) and
``sonar`` (heavier speckle, a higher noise floor, spurious echoes). A level is an env-config overlay,
shipped as ``configs/conditions/<factor>-<level>.yaml``, whose header gives each value's physical
meaning, units and source; it merges into an env config like any overlay
(``make_config(preset("current", 3))``, ``--env-config configs/conditions/current-3.yaml``, or by name
``load_config("current-3")``). Level 0 is the empty overlay. The levels, their sources and how the
current's level combines with a map's own current: docs/robustness.md.
"""

from __future__ import annotations

from typing import Any

from sparus_gym.checks import yaml_mapping
from sparus_gym.config import ConfigError, make_config
from sparus_gym.resources import shipped_file

__all__ = ["FACTORS", "LEVELS", "preset", "preset_name"]

#: The condition factors, each a section of the env config that its presets set.
FACTORS: tuple[str, ...] = ("current", "navigation", "sonar")
#: The severity levels: 0 is the env's defaults, 1–5 harder and harder.
LEVELS: tuple[int, ...] = (0, 1, 2, 3, 4, 5)


def preset_name(factor: str, level: int) -> str:
    """The preset's name, that of its file in ``configs/conditions/``: ``preset_name("current", 3)`` is
    ``"current-3"``."""
    _check(factor, level)
    return f"{factor}-{level}"


def preset(factor: str, level: int) -> dict[str, Any]:
    """The env-config overlay of ``factor`` at ``level`` (a new mapping each call; ``{}`` for level 0),
    checked to make a valid env config."""
    name = preset_name(factor, level)
    if level == 0:
        return {}
    source = f"configs/conditions/{name}.yaml"
    file = shipped_file("conditions", name)
    if file is None:
        raise ConfigError(f"{source}: the condition preset is not installed")
    overlay = yaml_mapping(file.read_text(), source, ConfigError)
    if list(overlay) != [factor]:
        raise ConfigError(f"{source}: a {factor} preset sets the {factor!r} section only, got {sorted(overlay)}")
    try:
        make_config(overlay)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from exc
    return overlay


def _check(factor: str, level: int) -> None:
    if factor not in FACTORS:
        raise ConfigError(f"unknown condition factor {factor!r}; the factors are {', '.join(FACTORS)}")
    if isinstance(level, bool) or level not in LEVELS:
        raise ConfigError(f"condition level must be one of {', '.join(map(str, LEVELS))}, got {level!r}")
