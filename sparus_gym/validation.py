"""Checks shared by the parsers of user-given mappings: unknown and missing keys, finite numbers, short reprs."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

__all__ = ["check_keys", "finite", "located", "show"]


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
