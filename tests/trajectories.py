"""Comparing what envs return, for the tests that check two runs give exactly the same."""

from __future__ import annotations

from typing import Any

import numpy as np


def equal(a: Any, b: Any) -> bool:
    """Whether two observations, infos or traces of them are exactly equal, arrays bit for bit."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(equal(a[k], b[k]) for k in a)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    return a == b
