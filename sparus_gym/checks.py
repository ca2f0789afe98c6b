"""Checks shared by the parsers of user-given mappings: unknown and missing keys, finite numbers, short reprs."""

from __future__ import annotations

import dataclasses
import math
import types
from collections.abc import Iterable
from typing import Any, TypeVar, get_args, get_origin, get_type_hints

import yaml

__all__ = ["check_keys", "check_parameters", "check_type", "finite", "located", "merged", "show", "yaml_mapping"]


def yaml_mapping(text: str, source: str, error: type[Exception] = ValueError, empty: bool = False) -> dict[str, Any]:
    """The YAML mapping in ``text`` (an empty text is an empty mapping where ``empty`` allows it);
    anything else raises ``error`` naming ``source``."""
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise error(f"{source}: not valid YAML ({' '.join(str(exc).split())})") from None
    if data is None and empty:
        return {}
    if not isinstance(data, dict):
        raise error(f"{source}: expected a YAML mapping at the top level, got {type(data).__name__}")
    return data


def located(where: str, message: str) -> str:
    """``message`` prefixed with the place it is about (``"start: ..."``), if there is one."""
    return f"{where}: {message}" if where else message


def show(value: Any) -> str:
    """The repr of a bad value, cut short enough for an error message."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def finite(value: Any) -> float | None:
    """The value as a float if it is a finite number (bools are not numbers), else None."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    try:
        x = float(value)
    except OverflowError:
        return None
    return x if math.isfinite(x) else None


def _named(what: str, keys: list[Any]) -> str:
    return f"{what}{'s' if len(keys) > 1 else ''} {', '.join(map(repr, keys))}"


def check_keys(
    keys: Iterable[Any],
    valid: Iterable[str],
    *,
    where: str = "",
    what: str = "key",
    required: Iterable[str] = (),
    error: type[Exception] = ValueError,
) -> None:
    """Raise ``error`` if ``keys`` holds one outside ``valid`` or lacks one of ``required``.

    The message names the place, every offending key and the valid ones, e.g.
    ``sonar: unknown config key 'rnage' (valid config keys: range, bins)``; ``what`` is the singular
    the message calls a key by.
    """
    given, valid = list(keys), list(valid)
    unknown = [key for key in given if key not in valid]
    missing = [key for key in required if key not in given]
    problems = []
    if unknown:
        problems.append(f"unknown {_named(what, unknown)} (valid {what}s: {', '.join(valid)})")
    if missing:
        problems.append(f"missing {_named(what, missing)}")
    if problems:
        raise error(located(where, "; ".join(problems)))


def check_type(value: Any, hint: Any, name: str, error: type[Exception] = ValueError) -> Any:
    """``value`` checked against a field's type ``hint`` (numbers finite, tuples of their length), ints
    taken for floats and lists for tuples; anything else raises ``error`` naming the field ``name``."""
    if isinstance(hint, types.UnionType):  # X | None
        options = [a for a in get_args(hint) if a is not type(None)]
        return None if value is None else check_type(value, options[0], name, error)
    origin = get_origin(hint)
    if origin is tuple:
        args = get_args(hint)
        if not isinstance(value, list | tuple) or (args[-1] is not Ellipsis and len(value) != len(args)):
            size = "numbers" if args[-1] is Ellipsis else f"{len(args)} numbers"
            raise error(f"{name} must be a list of {size}, got {show(value)}")
        return tuple(check_type(v, args[0], f"{name}[{k}]", error) for k, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, dict):
            raise error(f"{name} must be a mapping, got {show(value)}")
        return value
    if hint is float:
        x = finite(value)
        if x is None:
            raise error(f"{name} must be a finite number, got {show(value)}")
        return x
    if hint in (int, str, bool) and (not isinstance(value, hint) or (hint is int and isinstance(value, bool))):
        raise error(f"{name} must be {'an' if hint is int else 'a'} {hint.__name__}, got {show(value)}")
    return value


P = TypeVar("P")


def check_parameters(cls: type[P], name: str, values: dict[str, Any]) -> P:
    """Build the parameter dataclass ``cls`` of baseline ``name``: every field required, no unknown
    key, each of its type, numbers finite and within the class's ``BOUNDS`` (non-negative where it has
    none); errors name the baseline and the parameter."""
    valid = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    check_keys(values, valid, where=name, what="parameter", required=valid)
    hints = get_type_hints(cls)
    typed = {key: check_type(v, hints[key], f"{name}.{key}") for key, v in values.items()}
    bounds: dict[str, tuple[float, float]] = getattr(cls, "BOUNDS", {})
    for key, v in typed.items():
        low, high = bounds.get(key, (0.0, math.inf))
        if isinstance(v, int | float) and not isinstance(v, bool) and not low <= v <= high:
            raise ValueError(f"{name}.{key} must be within [{low:g}, {high:g}], got {v!r}")
    return cls(**typed)


def merged(base: dict[str, Any], over: dict[str, Any], whole: Iterable[str] = ()) -> dict[str, Any]:
    """``base`` with ``over`` on top: nested mappings are merged key by key, except under the keys in
    ``whole``, whose value ``over`` replaces as it is (a map given inline is one map, not a patch)."""
    whole = frozenset(whole)
    out = dict(base)
    for k, v in over.items():
        nested = isinstance(v, dict) and isinstance(out.get(k), dict) and k not in whole
        out[k] = merged(out[k], v, whole) if nested else v
    return out
