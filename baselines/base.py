"""Common base of scripted policies: the stable-baselines3 predictor interface over single observations."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, TypeVar, get_type_hints

import numpy as np

from sparus_gym.checks import check_keys, check_type
from sparus_gym.config import EnvConfig, make_config

__all__ = ["Platform", "ScriptedPolicy", "parameters"]

P = TypeVar("P")


def parameters(cls: type[P], name: str, values: dict[str, Any]) -> P:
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


@dataclass(frozen=True)
class Platform:
    """What a scripted policy knows of the env it drives in, all read from the env's config: the
    sonar's geometry, the vehicle's hull and set-point limits, the agent period and the scales the
    observation is normalised by. A policy holds none of these of its own, so it cannot disagree with
    the env (a planner with a 50 m sonar in a 30 m env marks every beam that saw nothing as a hit)."""

    sonar_range: float  # [m]
    beam_width: float  # the sonar's horizontal beam width [rad]
    max_surge: float  # surge set-point of action +1 [m/s]
    max_reverse: float  # astern set-point of action -1 [m/s]
    max_yaw_rate: float  # yaw-rate set-point of action ±1 [rad/s]
    hull_radius: float  # [m]
    hull_half_length: float  # half the distance between the hull's end-cap centres [m]
    control_period: float  # time between decisions [s]
    sectors: int  # bearing sectors of the ``sectors`` observation
    goal_scale: float  # the observation's goal distance is divided by this [m]

    @classmethod
    def of(cls, config: EnvConfig | dict[str, Any] | None = None) -> Platform:
        """The platform of the env ``config`` (an :class:`EnvConfig` or its overrides; None: the defaults)."""
        c = config if isinstance(config, EnvConfig) else make_config(config)
        v = c.vehicle
        return cls(
            sonar_range=c.sonar.range,
            beam_width=math.radians(c.sonar.beam_width),
            max_surge=v.max_surge,
            max_reverse=v.max_reverse,
            max_yaw_rate=v.max_yaw_rate,
            hull_radius=v.hull_radius,
            hull_half_length=(v.length - v.diameter) / 2,
            control_period=c.control_period,
            sectors=c.observation.sectors,
            goal_scale=c.observation.goal_scale,
        )


class ScriptedPolicy:
    """A policy written by hand, usable wherever SB3 expects ``model.predict``.

    Subclasses implement :meth:`act` for one observation; :meth:`predict` accepts one observation or
    a batch (a leading env axis, as a ``VecEnv`` gives) and returns actions shaped to match. The
    ``state`` is passed through untouched; ``episode_start`` resets per-env memory via :meth:`reset`.

    Args:
        env_config: The config of the env the policy drives in (an :class:`EnvConfig` or its
            overrides; None: the default env), whose :class:`Platform` the policy reads.
    """

    #: The ``obs_mode`` the policy reads.
    obs_mode = "sectors"
    #: Its actions are the commands themselves.
    action_mode = "direct"
    #: Set by a policy that has given up on reaching the goal; the evaluation then ends the episode.
    gave_up = False

    def __init__(self, env_config: EnvConfig | dict[str, Any] | None = None) -> None:
        self.platform = Platform.of(env_config)

    def reset(self, index: int = 0) -> None:
        """Forget what was learnt during the episode of env ``index`` (stateless policies: nothing)."""

    def act(self, obs: Any, index: int) -> np.ndarray:
        """Action in [-1, 1]² for the single observation ``obs`` of env ``index``."""
        raise NotImplementedError

    def predict(
        self,
        observation: Any,
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """SB3-style prediction for one observation or a batch."""
        batched = _is_batched(observation)
        if not batched:
            if episode_start is not None and bool(np.asarray(episode_start).ravel()[0]):
                self.reset(0)
            return self.act(observation, 0).astype(np.float32), state
        n = _batch_size(observation)
        starts = np.zeros(n, dtype=bool) if episode_start is None else np.asarray(episode_start, dtype=bool)
        actions = np.empty((n, 2), dtype=np.float32)
        for i in range(n):
            if starts[i]:
                self.reset(i)
            single = {k: v[i] for k, v in observation.items()} if isinstance(observation, dict) else observation[i]
            actions[i] = self.act(single, i)
        return actions, state


def _is_batched(observation: Any) -> bool:
    if isinstance(observation, dict):
        return np.asarray(observation["nav"]).ndim == 2
    return np.asarray(observation).ndim == 2


def _batch_size(observation: Any) -> int:
    if isinstance(observation, dict):
        return len(observation["nav"])
    return len(observation)
