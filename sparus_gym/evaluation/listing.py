"""What ships with sparus-gym, one line each: ``sparus-gym list [KIND]``."""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

from sparus_gym.resources import shipped_file, shipped_names

__all__ = ["KINDS", "shipped"]


def _first_comment(kind: str) -> Callable[[str], str]:
    """The description of a shipped YAML file: the first sentence of its leading comment."""

    def describe(name: str) -> str:
        file = shipped_file(kind, name)
        words = []
        for line in file.read_text().splitlines() if file is not None else []:
            if not line.startswith("#") or not line.strip("# "):
                break
            words.append(line.lstrip("# ").strip())
        return _sentence(" ".join(words))

    return describe


def _sentence(text: str) -> str:
    """The first sentence of ``text``, in plain text (no Markdown or reST code marks)."""
    text = re.sub(r"`+([^`]*)`+", r"\1", text)
    end = re.search(r"(?<!\bal)(?<!e\.g)(?<!i\.e)\.(\s|$)", text)  # not at "et al." or "e.g."
    return text[: end.start() + 1] if end else text


def _baselines() -> list[tuple[str, str]]:
    from sparus_gym.baselines import BASELINES

    return [(name, _first_line(cls.__doc__)) for name, cls in BASELINES.items()]


def _first_line(doc: str | None) -> str:
    return _sentence(" ".join((doc or "").strip().split("\n\n")[0].split()))


def _agents() -> list[tuple[str, str]]:
    from importlib import resources

    from sparus_gym.agents import agent_env_kwargs, agent_names, agent_scores

    folder = resources.files("sparus_gym.agents")
    out = []
    for name in agent_names():
        card = (folder / f"{name}.md").read_text()
        summary = _sentence(next((line for line in card.splitlines()[1:] if line.strip()), "").rstrip(","))
        drives_on_dwa = (agent_env_kwargs(name) or {}).get("action_mode") == "dwa-residual"
        out.append((name, f"{summary} — {_headline(agent_scores(name), drives_on_dwa)}"))
    return out


def _headline(scores: dict[str, Any] | None, drives_on_dwa: bool = False) -> str:
    """An agent's success rate on each suite it was scored on, where the suite's maps are still those
    it was scored on; a suite whose maps have changed since is named as not scored. An agent that
    ``drives_on_dwa`` has no current scores once the DWA stack has changed."""
    from sparus_gym.maps import load_suite
    from sparus_gym.planning.move_base import stack_digest

    if not scores:
        return "not scored on the current suites"
    if drives_on_dwa and scores.get("dwa_stack") != stack_digest():
        return (f"not scored with today's DWA, which it drives on (its scores of {scores['version']} are of an "
                "earlier planning code or configs/baselines/dwa.yaml)")
    current, stale = [], []
    for suite, s in scores["suites"].items():
        try:
            version = load_suite(suite).version
        except ValueError:  # a suite that no longer ships
            version = None
        if version == s.get("suite_version"):
            current.append(f"{suite} {s['success_rate']:.2f}")
        else:
            stale.append(suite)
    parts = [f"success ({scores['version']}, {_episodes(scores)} episodes each): {', '.join(current)}"] if current \
        else []
    if stale:
        parts.append(f"not scored on the current maps of {', '.join(stale)}")
    return "; ".join(parts)


def _episodes(scores: dict[str, Any]) -> str:
    counts = sorted({s["episodes"] for s in scores["suites"].values()})
    return "/".join(map(str, counts))


def _files(kind: str) -> Callable[[], list[tuple[str, str]]]:
    return lambda: [(name, _first_comment(kind)(name)) for name in shipped_names(kind)]


#: Kind → (heading, its items as (name, description)).
KINDS: dict[str, tuple[str, Callable[[], list[tuple[str, str]]]]] = {
    "baselines": ("scripted policies (--policy NAME)", _baselines),
    "agents": ("trained agents (--policy NAME; benchmark success as measured on the current suites)", _agents),
    "maps": ("maps (--map NAME)", _files("maps")),
    "suites": ("evaluation and validation suites (--suite NAME)", _files("suites")),
    "env-configs": ("env configs (--env-config NAME)", _files("env")),
    "training-configs": ("training configs (sparus-gym train --config NAME)", _files("ppo")),
    "sweeps": ("search spaces (sparus-gym tune --config NAME)", _files("tune")),
}


def shipped(kinds: list[str] | None = None) -> list[tuple[str, list[tuple[str, str]]]]:
    """For each of ``kinds`` (all if None): its heading and its items."""
    unknown = [k for k in kinds or [] if k not in KINDS]
    if unknown:
        raise ValueError(f"nothing of kind {', '.join(map(repr, unknown))} ships; kinds: {', '.join(KINDS)}")
    return [(KINDS[k][0], KINDS[k][1]()) for k in (kinds or list(KINDS))]
