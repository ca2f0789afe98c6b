"""Scripted policies with the stable-baselines3 predictor interface, selected by name.

Parameters come from ``configs/baselines/<name>.yaml`` where one is shipped; keyword arguments to
:func:`make_baseline` override them.
"""

from __future__ import annotations

from typing import Any

import yaml
from sparus_gym.baselines.apf import APFPolicy
from sparus_gym.baselines.base import Platform, ScriptedPolicy
from sparus_gym.baselines.bug2 import Bug2Policy
from sparus_gym.baselines.dwa import DWAOraclePolicy, DWAParams, DWAPolicy
from sparus_gym.baselines.reactive import ReactivePolicy
from sparus_gym.baselines.simple import RandomPolicy, StraightPolicy
from sparus_gym.baselines.vfh import VFHPolicy

from sparus_gym.config import EnvConfig
from sparus_gym.resources import shipped_file

__all__ = [
    "BASELINES",
    "APFPolicy",
    "Bug2Policy",
    "DWAOraclePolicy",
    "DWAParams",
    "DWAPolicy",
    "Platform",
    "RandomPolicy",
    "ReactivePolicy",
    "ScriptedPolicy",
    "StraightPolicy",
    "VFHPolicy",
    "baseline_params",
    "make_baseline",
]

#: Name → class of every shipped scripted policy.
BASELINES: dict[str, type[ScriptedPolicy]] = {
    "dwa": DWAPolicy,
    "dwa-oracle": DWAOraclePolicy,
    "apf": APFPolicy,
    "vfh": VFHPolicy,
    "bug2": Bug2Policy,
    "reactive": ReactivePolicy,
    "straight": StraightPolicy,
    "random": RandomPolicy,
}

#: Baselines that share another's parameter file.
_PARAMS_OF = {"dwa-oracle": "dwa"}


def baseline_params(name: str) -> dict[str, Any]:
    """The shipped parameters of baseline ``name`` (empty if it has no YAML file)."""
    file = shipped_file("baselines", _PARAMS_OF.get(name, name))
    if file is None:
        return {}
    data = yaml.safe_load(file.read_text()) or {}
    if not isinstance(data, dict):
        raise ValueError(f"configs/baselines/{name}.yaml must be a mapping of parameters")
    return data


def make_baseline(name: str, env_config: EnvConfig | dict[str, Any] | None = None, **overrides: Any) -> ScriptedPolicy:
    """The scripted policy called ``name`` for the env ``env_config`` (an :class:`EnvConfig` or its
    overrides; None: the default env), with its shipped parameters and ``overrides`` on top."""
    if name not in BASELINES:
        raise ValueError(f"unknown baseline {name!r}; available: {sorted(BASELINES)}")
    return BASELINES[name](env_config, **{**baseline_params(name), **overrides})
