"""Common base of scripted policies: the stable-baselines3 predictor interface over single observations,
and the :class:`Expert` protocol by which the evaluation and the imitation's labelling drive them."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from sparus_gym.config import EnvConfig
from sparus_gym.maps import Map
from sparus_gym.planning.platform import Platform

__all__ = ["Expert", "Platform", "Pose", "ScriptedPolicy"]

#: A true pose as the envs' infos give it: x, y [m] and yaw [rad], counter-clockwise from +x.
Pose = np.ndarray | tuple[float, float, float]


@runtime_checkable
class Expert(Protocol):
    """A scripted policy as the evaluation drives it and the imitation's collection asks it for labels.

    It reads the observation of its own ``obs_mode``, made from the env config beside the agent's
    (``sparus_gym.envs.actions.expert_view``), and may give up (``gave_up``, which ends the episode). One
    that reads the truth (``dwa-oracle``, a bound on what better sensing gives) takes it through
    :meth:`use_true_map` and :meth:`use_true_pose`; every other ignores them. Any object with these
    members is one (``isinstance(policy, Expert)``); a learned model is not.
    """

    #: The ``obs_mode`` it reads.
    obs_mode: str
    #: Set once it has given up on reaching the goal.
    gave_up: bool

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """SB3-style prediction for one observation or a batch."""
        ...

    def use_true_map(self, world_map: Map, hull_radius: float) -> None:
        """Take the episode's true map: called at each reset, before the first decision."""
        ...

    def use_true_pose(self, pose: Pose) -> None:
        """Take the vehicle's true pose (its info's ``pose``): called before each decision."""
        ...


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

    def use_true_map(self, world_map: Map, hull_radius: float) -> None:
        """Ignore the true map: a scripted policy reads its observations only (see :class:`Expert`)."""

    def use_true_pose(self, pose: Pose) -> None:
        """Ignore the true pose: a scripted policy reads its observations only (see :class:`Expert`)."""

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
