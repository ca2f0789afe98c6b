"""A scripted planner's command under the agent's action: the ``dwa-residual`` action mode.

Residual policy learning (Silver et al., 2018, arXiv 1812.06298; Johannink et al., 2019, arXiv
1812.03201): each env runs its own DWA stack (:class:`~sparus_gym.planning.move_base.MoveBase`, the
``dwa`` baseline's, with its parameters from ``configs/baselines/dwa.yaml``) on the ``dict`` observation of the
state the agent observes — the beams of the last step, the navigation estimate, the goal and the
operating area, all it reads when it drives alone — and the vehicle is sent the DWA's command plus the
agent's action, clipped to [-1, 1]². The agent sees the command under the ``assist`` key of its (dict)
observation. A zero action drives as the DWA does, so training starts from the planner and learns where
to depart from it.

The planner keeps state over an episode (costmap, plan, current estimate, recoveries) and counts one
control period per call, so each env's planner is asked once per state: after a reset or a step of
that env, by the first of the observation and the step that needs its command.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from gymnasium import spaces

from sparus_gym.config import EnvConfig
from sparus_gym.envs.observation import Observation, Snapshot, make_observation
from sparus_gym.planning.move_base import MoveBase, shipped_params
from sparus_gym.planning.platform import Platform

__all__ = ["PLANNER_OBS_MODE", "Assist", "AssistedObservation", "expert_view"]

#: The observation mode the planners read.
PLANNER_OBS_MODE = "dict"


def expert_view(config: EnvConfig, max_beams: int, obs_mode: str = PLANNER_OBS_MODE) -> Observation:
    """The observation a planner or an expert reads beside the agent's: ``obs_mode`` in place of the
    agent's, with everything else (sensors, scales, sizes) the env ``config``'s.

    Args:
        config: The env configuration.
        max_beams: Most pings per step (``Simulation.max_beams``).
        obs_mode: The mode it reads (a baseline's ``obs_mode``).
    """
    return make_observation(dataclasses.replace(config, obs_mode=obs_mode), max_beams)


class Assist:
    """The commands of ``n`` envs' planners, one planner per env.

    Args:
        config: The env configuration; ``action_mode`` names the planner.
        n: Number of envs.
        max_beams: Most pings per step (the ``dict`` observation's beam rows).
    """

    def __init__(self, config: EnvConfig, n: int, max_beams: int) -> None:
        platform, params = Platform.of(config), shipped_params()
        self.planners = [MoveBase(platform, params) for _ in range(n)]
        self.view = expert_view(config, max_beams)
        self.command = np.zeros((n, 2), dtype=np.float32)
        self._fresh = np.zeros(n, dtype=np.bool_)  # the command is that of the env's current state
        self._start = np.ones(n, dtype=np.bool_)  # the next call starts the planner's episode

    def restart(self, row: int) -> None:
        """Env ``row`` starts an episode: its planner forgets the last one at its next call."""
        self._fresh[row], self._start[row] = False, True

    def advance(self, live: np.ndarray) -> None:
        """The ``live`` envs have stepped: their commands are of the state before."""
        self._fresh[live] = False

    def commands(self, snap: Snapshot) -> np.ndarray:
        """Each env's planner command (n, 2) for the state ``snap``, asking only the planners whose env
        has changed since their last call."""
        stale = np.flatnonzero(~self._fresh).tolist()
        if stale:
            seen = self.view.observe(snap)
            for i in stale:
                if self._start[i]:
                    self.planners[i].reset()
                self.command[i] = self.planners[i].act({key: value[i] for key, value in seen.items()})
            self._start[stale] = False
            self._fresh[stale] = True
        return self.command


class AssistedObservation:
    """The dict observation of ``base`` with the planner's command under ``assist``."""

    def __init__(self, base: Observation, assist: Assist) -> None:
        self.base = base
        self.assist = assist

    def space(self) -> spaces.Dict:
        base = self.base.space()
        assert isinstance(base, spaces.Dict), "the config admits residual action modes with dict observations only"
        return spaces.Dict({**base.spaces, "assist": spaces.Box(-1.0, 1.0, (2,), np.float32)})

    def observe(self, snap: Snapshot) -> dict[str, np.ndarray]:
        return {**self.base.observe(snap), "assist": self.assist.commands(snap).copy()}
