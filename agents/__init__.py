"""Trained agents shipped with sparus-gym: model zips, their statistics, model cards and a checksum manifest.

``manifest.json`` maps each agent's name to its files and their SHA-256. Model zips are pickles, so
:func:`agent_files` hashes every file and refuses any that does not match before anything loads it.
"""

from __future__ import annotations

import hashlib
import json
from importlib import resources
from pathlib import Path
from typing import Any

__all__ = ["AgentChecksumError", "agent_env_kwargs", "agent_files", "agent_names", "agent_scores", "sha256"]

_MANIFEST = "manifest.json"


class AgentChecksumError(ValueError):
    """A shipped agent's file differs from the manifest: changed, corrupted or replaced."""


def _root(root: Path | None) -> Path:
    return root if root is not None else Path(str(resources.files("sparus_gym.agents")))


def _manifest(root: Path | None) -> dict[str, Any]:
    file = _root(root) / _MANIFEST
    if not file.is_file():
        return {}
    data = json.loads(file.read_text())
    if not isinstance(data, dict):
        raise ValueError(f"{file}: the manifest must map agent names to their files")
    return data


def agent_names(root: Path | None = None) -> list[str]:
    """Names of the shipped agents."""
    return sorted(_manifest(root))


def agent_env_kwargs(name: str, root: Path | None = None) -> dict[str, Any] | None:
    """The env keywords shipped agent ``name`` was trained with (its manifest's ``env_kwargs``), or
    None if the manifest does not say."""
    manifest = _manifest(root)
    if name not in manifest:
        raise ValueError(f"no shipped agent {name!r}; shipped: {', '.join(sorted(manifest)) or 'none'}")
    kwargs = manifest[name].get("env_kwargs")
    if kwargs is not None and not isinstance(kwargs, dict):
        raise ValueError(f"{_root(root) / _MANIFEST}: env_kwargs of {name!r} must be a mapping, got {kwargs!r}")
    return kwargs


def agent_scores(name: str, root: Path | None = None) -> dict[str, Any] | None:
    """The benchmark scores of shipped agent ``name`` recorded in its manifest entry (written by
    ``scripts/agent_scores.py`` from a ``sparus-gym evaluate`` results file), or None if it has none:
    ``{"version": the package version they were measured with, "command": ..., "suites": {suite:
    {"suite_version", "episodes", "success_rate", "collision_rate"}}}``."""
    manifest = _manifest(root)
    if name not in manifest:
        raise ValueError(f"no shipped agent {name!r}; shipped: {', '.join(sorted(manifest)) or 'none'}")
    scores = manifest[name].get("scores")
    if scores is not None and not (isinstance(scores, dict) and isinstance(scores.get("suites"), dict)):
        raise ValueError(f"{_root(root) / _MANIFEST}: scores of {name!r} must be a mapping with 'suites'")
    return scores


def sha256(path: Path) -> str:
    """The SHA-256 of a file, hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def agent_files(name: str, root: Path | None = None) -> dict[str, Path]:
    """The verified files of shipped agent ``name``: ``{"model": ..., "vecnormalize": ...}`` (if it has one).

    Raises:
        ValueError: No agent of that name.
        AgentChecksumError: A file is missing or its SHA-256 is not the manifest's.
    """
    manifest = _manifest(root)
    if name not in manifest:
        raise ValueError(f"no shipped agent {name!r}; shipped: {', '.join(sorted(manifest)) or 'none'}")
    files = {}
    for role, entry in manifest[name]["files"].items():
        path = _root(root) / entry["file"]
        if not path.is_file():
            raise AgentChecksumError(f"agent {name!r}: {path} is missing")
        actual = sha256(path)
        if actual != entry["sha256"]:
            raise AgentChecksumError(
                f"agent {name!r}: {path} has SHA-256 {actual}, the manifest says {entry['sha256']}; "
                "the file was changed or corrupted, refusing to load it"
            )
        files[role] = path
    return files
