"""Modules that moved into the layer subpackages in 0.13.0 stay importable under their old names for
one release, with a ``DeprecationWarning`` naming the new one."""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from types import ModuleType

__all__ = ["MOVED"]

#: Old module name → new module name.
MOVED = {
    **{f"sparus_gym.{m}": f"sparus_gym.sim.{m}"
       for m in ("world", "raycast", "vehicle", "current", "navigation", "sonar", "detector", "memory")},
    **{f"sparus_gym.{m}": f"sparus_gym.planning.{m}" for m in ("route", "arcs", "progress")},
    "sparus_gym.baselines.costmap": "sparus_gym.planning.costmap",
    "sparus_gym.baselines.planner": "sparus_gym.planning.global_planner",
    **{f"sparus_gym.{m}": f"sparus_gym.envs.{m}" for m in ("simulation", "observation", "render", "play", "video")},
    "sparus_gym.assist": "sparus_gym.envs.actions",
    "sparus_gym.sb3": "sparus_gym.training.sb3",
    "sparus_gym.imitation": "sparus_gym.training.imitation",
    "sparus_gym.tuning": "sparus_gym.training.sweeps",
    **{f"sparus_gym.{m}": f"sparus_gym.evaluation.{m}"
       for m in ("models", "metrics", "plots", "distributed", "listing")},
    "sparus_gym.validation": "sparus_gym.checks",
}


class _Alias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def find_spec(self, name: str, path: object = None, target: object = None) -> importlib.machinery.ModuleSpec | None:
        return importlib.machinery.ModuleSpec(name, self) if name in MOVED else None

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        new = MOVED[spec.name]
        warnings.warn(f"{spec.name} moved to {new}; the old name goes in the next release",
                      DeprecationWarning, stacklevel=2)
        return importlib.import_module(new)

    def exec_module(self, module: ModuleType) -> None:
        """The module is the new one, already executed."""


def install() -> None:
    """Resolve the old names (idempotent)."""
    if not any(isinstance(f, _Alias) for f in sys.meta_path):
        sys.meta_path.append(_Alias())
