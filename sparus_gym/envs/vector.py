"""``SparusMSIS-v0`` as a native Gymnasium vector env: ``gym.make_vec("SparusMSIS-v0", num_envs=N)``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from sparus_gym.config import EnvConfig, make_config
from sparus_gym.envs.simulation import Simulation, StepResult
from sparus_gym.envs.sparus_msis import check_actions, row_of
from sparus_gym.envs.stepping import Batch

__all__ = ["SparusMSISVectorEnv", "reset_seeds"]


class SparusMSISVectorEnv(VectorEnv):
    """``num_envs`` SparusMSIS-v0 envs stepped together by one simulation core.

    Env ``i`` reset with seed ``s`` follows exactly the trajectory of ``gym.make("SparusMSIS-v0")``
    reset with seed ``s`` under the same actions: each env draws from its own generator in the same
    order. ``reset(seed=s)`` seeds env ``i`` with ``s + i`` (a list gives each its own seed), as
    Gymnasium's sync and async vector envs do.

    Args:
        num_envs: Number of envs.
        render_mode: ``"rgb_array"`` renders env 0 (or None).
        config: As for ``gym.make``; keyword ``overrides`` are applied on top.
        max_episode_steps: Episodes are truncated after this many steps (``make_vec`` passes the
            registered 1200).
        autoreset_mode: Gymnasium's ``NEXT_STEP`` (default: the step after an episode ends resets
            that env, returns its first observation with reward 0, and ignores its action),
            ``SAME_STEP`` (reset within the ending step; the last observation and info go to
            ``infos["final_obs"]`` and ``infos["final_info"]``) or ``DISABLED`` (reset ended envs
            with ``reset(options={"reset_mask": mask})``).

    ``reset(options=...)`` takes ``map`` and ``map_seed`` (one value for all envs or a list with one
    per env) and ``reset_mask``. Infos are dicts of arrays with ``_key`` masks (``pose`` of shape
    ``(num_envs, 3)``); every env reports every key of the single env's info at every step. The
    episodes' maps are ``sim.maps``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: str | None = None,
        config: EnvConfig | dict[str, Any] | str | None = None,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **overrides: Any,
    ) -> None:
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode}
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.config = make_config(config, **overrides)
        self.sim = Simulation(self.config, num_envs, max_episode_steps)
        #: The envs' stepping path (their generators, which episodes have ended, the infos).
        self.batch = Batch(self.sim)
        self.single_observation_space = self.sim.observation.space()
        self.single_action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._started = False
        self.renderer: Any = None

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        options = dict(options or {})
        mask = np.asarray(options.pop("reset_mask", np.ones(self.num_envs, dtype=np.bool_)))
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
            raise ValueError(f"reset_mask must be a bool array of shape ({self.num_envs},), got {mask!r}")
        if not self._started and not mask.all():
            raise ValueError("the first reset must reset every env (reset_mask all True)")
        seeds = reset_seeds(seed, self.num_envs)
        per_env = _per_env_options(options, self.num_envs)
        for i in np.flatnonzero(mask).tolist():
            self.reset_env(i, seeds[i], per_env[i])
        self._started = True
        return self.sim.observe(), self._infos(None)

    def reset_env(self, i: int, seed: int | None = None, options: dict[str, Any] | None = None) -> None:
        """Reset env ``i`` as ``SparusMSISEnv.reset(seed=seed)`` does: a new generator only when seeded."""
        self.batch.reset(i, seed, options)

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._started:
            raise RuntimeError("call reset() before step()")
        act = check_actions(actions, self.num_envs)
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and self.batch.ended.any():
            ended = np.flatnonzero(self.batch.ended).tolist()
            raise RuntimeError(f"envs {ended} have ended: reset them with reset_mask first")
        # NEXT_STEP: the envs just reset are not live, so their reward and flags of this step are 0.
        pending = self.batch.restart_ended() if mode == AutoresetMode.NEXT_STEP else np.zeros(self.num_envs, bool)
        same = mode == AutoresetMode.SAME_STEP
        step = self.batch.step(act, live=~pending, restart=self.batch.restart if same else None, final_obs=same)
        result, done = step.result, step.ended
        infos = _masked(step.infos, self.num_envs)
        if same and done.any():
            final_obs = np.array([row_of(step.final_obs, i) if done[i] else None for i in range(self.num_envs)],
                                 dtype=object)
            final_info = infos
            infos = _merge_rows(infos, self._infos(None), done)
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            infos["final_info"], infos["_final_info"] = final_info, done.copy()
        return step.obs, result.reward.astype(np.float64), result.terminated.copy(), result.truncated.copy(), infos

    def _infos(self, result: StepResult | None) -> dict[str, Any]:
        """The single env's info, key by key as arrays over the envs (after a reset if ``result`` is None)."""
        return _masked(self.batch.infos(result), self.num_envs)

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """An RGB picture of env 0."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to make_vec")
            return None
        if self.renderer is None:
            from sparus_gym.envs.render import Renderer

            self.renderer = Renderer(self.config, human=False, fps=self.metadata["render_fps"])
        return self.renderer.draw(self.sim.render_state(0))

    def close_extras(self, **kwargs: Any) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None


def _masked(columns: dict[str, np.ndarray], n: int) -> dict[str, Any]:
    """The info columns of ``n`` envs with Gymnasium's ``_key`` masks: every env reports every key."""
    every = np.ones(n, dtype=np.bool_)
    info: dict[str, Any] = {}
    for key, value in columns.items():
        info[key], info[f"_{key}"] = value, every
    return info


def _merge_rows(step: dict[str, Any], reset: dict[str, Any], rows: np.ndarray) -> dict[str, Any]:
    """``step`` infos with the ``rows`` taken from ``reset``."""
    out: dict[str, Any] = {}
    for key, value in step.items():
        if key.startswith("_"):
            out[key] = value
        else:
            out[key] = np.where(rows.reshape(-1, *([1] * (value.ndim - 1))), reset[key], value)
    return out


def reset_seeds(seed: int | list[int | None] | None, n: int) -> list[int | None]:
    """One seed per env: ``seed + i`` for an int, the list itself, or None for all."""
    if seed is None:
        return [None] * n
    if isinstance(seed, int | np.integer):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"reset needs {n} seeds, one per env, got {len(seeds)}")
    return seeds


def _per_env_options(options: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """Split reset options into one dict per env; a list value gives each env its own."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, value in options.items():
        values = list(value) if isinstance(value, list | tuple | np.ndarray) else [value] * n
        if len(values) != n:
            raise ValueError(f"reset option {key!r} needs one value per env ({n}), got {len(values)}")
        for d, v in zip(out, values, strict=True):
            if v is not None:
                d[key] = v
    return out
