"""Files shipped in ``sparus_gym.configs`` (the repository's ``configs/`` folder, installed in the package)."""

from __future__ import annotations

from importlib import resources
from importlib.abc import Traversable

__all__ = ["shipped_file", "shipped_names"]


def shipped_file(kind: str, name: str) -> Traversable | None:
    """The shipped ``configs/<kind>/<name>.yaml``, or None if there is none."""
    file = resources.files("sparus_gym.configs") / kind / f"{name}.yaml"
    return file if file.is_file() else None


def shipped_names(kind: str) -> list[str]:
    """Names of the YAML files shipped in ``configs/<kind>/``."""
    folder = resources.files("sparus_gym.configs") / kind
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml")) if folder.is_dir() else []
