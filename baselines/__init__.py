"""Scripted policies with the stable-baselines3 predictor interface, selected by name."""

from __future__ import annotations

from typing import Any

from .base import ScriptedPolicy
from .reactive import ReactivePolicy
from .simple import RandomPolicy, StraightPolicy

__all__ = ["BASELINES", "RandomPolicy", "ReactivePolicy", "ScriptedPolicy", "StraightPolicy", "make_baseline"]

#: Name → class of every shipped scripted policy.
BASELINES: dict[str, type[ScriptedPolicy]] = {
    "reactive": ReactivePolicy,
    "straight": StraightPolicy,
    "random": RandomPolicy,
}


def make_baseline(name: str, **kwargs: Any) -> ScriptedPolicy:
    """The scripted policy called ``name``, built with ``kwargs``."""
    if name not in BASELINES:
        raise ValueError(f"unknown baseline {name!r}; available: {sorted(BASELINES)}")
    return BASELINES[name](**kwargs)
