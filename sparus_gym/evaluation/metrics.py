"""Benchmark metrics: episode outcomes, Wilson intervals, SPL."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from scipy.stats import binomtest

__all__ = ["OUTCOMES", "classify", "spl", "wilson_interval"]

#: Mutually exclusive episode outcomes. ``aborted``: the policy declared the goal unreachable.
OUTCOMES = ("success", "collision", "out_of_bounds", "timeout", "aborted")


def classify(info: dict[str, Any], truncated: bool, aborted: bool = False) -> str:
    """Outcome of a finished episode from its last ``info``.

    Success needs the goal reached without a collision; a truncated episode is a timeout.
    """
    if info["is_success"]:
        return "success"
    if info["collision"]:
        return "collision"
    if info["out_of_bounds"]:
        return "out_of_bounds"
    if aborted:
        return "aborted"
    if truncated:
        return "timeout"
    raise ValueError("the episode has not ended: not terminated, truncated nor aborted")


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (scipy's ``binomtest(...).proportion_ci``)."""
    if n <= 0:
        raise ValueError(f"need at least one trial, got n={n}")
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be in [0, n], got {successes} of {n}")
    ci = binomtest(successes, n).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def spl(success: Sequence[bool], shortest: Sequence[float], travelled: Sequence[float]) -> float:
    """Success weighted by path length (Anderson et al. 2018): mean of S_i ℓ_i / max(p_i, ℓ_i)."""
    if not (len(success) == len(shortest) == len(travelled)) or not success:
        raise ValueError("spl needs equally long, non-empty sequences")
    total = 0.0
    for s, best, path in zip(success, shortest, travelled, strict=True):
        if s:
            if not best > 0 or math.isinf(best):
                raise ValueError(f"a successful episode needs a finite positive shortest path, got {best}")
            total += best / max(path, best)
    return total / len(success)
