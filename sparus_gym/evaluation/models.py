"""Trained models as policies: loading SB3 zips with their normalisation statistics.

A model ``X.zip`` keeps its ``VecNormalize`` statistics beside it in ``X_vecnormalize.pkl``; SB3's
checkpoints ``rl_model_N_steps.zip`` in ``rl_model_vecnormalize_N_steps.pkl``. Model zips and the
statistics are pickles: loading one runs code from whoever wrote it, so only load files you trust
(shipped agents are checked against their SHA-256 first, see ``sparus_gym.agents``). A file that is
missing, truncated or corrupt, or statistics made for other observations than the model's, is a
:class:`ModelError` naming the file and what is wrong with it.
"""

from __future__ import annotations

import json
import pickle
import re
import zipfile
import zlib
from importlib import import_module
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

__all__ = ["ALGOS", "LearnedPolicy", "ModelError", "action_mode_of", "algo_class", "check_model_zip", "is_batched",
           "load_model", "load_policy", "map_obs", "obs_mode_of", "read_vecnormalize", "save_model",
           "training_env_kwargs", "vecnormalize_candidates", "vecnormalize_path"]

#: Algorithm name (as in the training configs) → "module:class".
ALGOS = {
    "ppo": "stable_baselines3:PPO",
    "sac": "stable_baselines3:SAC",
    "recurrent_ppo": "sb3_contrib:RecurrentPPO",
}

# The module of a saved policy class tells which algorithm wrote the zip.
_POLICY_MODULES = {
    "stable_baselines3.common.policies": "ppo",
    "stable_baselines3.sac.policies": "sac",
    "sb3_contrib.common.recurrent.policies": "recurrent_ppo",
}

_CHECKPOINT = re.compile(r"^(?P<prefix>.+)_(?P<steps>\d+)_steps$")
# What every SB3 model zip holds: the algorithm's data (JSON) and the policy's weights.
_MEMBERS = ("data", "policy.pth")


class ModelError(ValueError):
    """A model file that cannot be used: missing, not an SB3 zip, or made for another observation."""


def algo_class(name: str) -> Any:
    """The SB3 algorithm class called ``name`` (a key of :data:`ALGOS`)."""
    if name not in ALGOS:
        raise ValueError(f"unknown algo {name!r}; valid: {', '.join(ALGOS)}")
    module, cls = ALGOS[name].split(":")
    try:
        return getattr(import_module(module), cls)
    except ImportError as exc:
        extra = "sb3-contrib" if module == "sb3_contrib" else "stable-baselines3"
        raise ImportError(f"algo {name!r} needs {extra}: pip install \"sparus-gym[train]\"") from exc


def vecnormalize_path(model: Path) -> Path:
    """Where the ``VecNormalize`` statistics of ``model`` live (the file may not exist)."""
    m = _CHECKPOINT.match(model.stem)
    if m:
        return model.with_name(f"{m['prefix']}_vecnormalize_{m['steps']}_steps.pkl")
    return model.with_name(f"{model.stem}_vecnormalize.pkl")


def save_model(model: Any, path: Path) -> None:
    """Save ``model`` and, if it trains under ``VecNormalize``, its statistics beside it."""
    model.save(path)
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:
        normalizer.save(str(vecnormalize_path(path)))


def check_model_zip(path: Path) -> str:
    """The algorithm (a key of :data:`ALGOS`) of model zip ``path``, checked whole first: a file that is
    missing, truncated, corrupt or not an SB3 model is a :class:`ModelError` naming it."""
    if not path.is_file():
        raise _no_model(path)
    not_model = f"{path}: not a stable-baselines3 model zip"
    try:
        with zipfile.ZipFile(path) as z:
            bad = z.testzip()  # reads every member against its checksum
            missing = [m for m in _MEMBERS if m not in z.namelist()]
            if bad is None and not missing:
                data = json.loads(z.read("data"))
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
        raise ModelError(f"{not_model}: the file is truncated or corrupt ({exc})") from exc
    except ValueError as exc:  # the JSON, or its text
        raise ModelError(f"{not_model}: its data entry is corrupt ({exc})") from exc
    if bad is not None:
        raise ModelError(f"{not_model}: the file is corrupt ({bad} in it fails its checksum)")
    if missing:
        # A truncated file can end inside a zip it stores (torch saves the weights as one): its members show.
        raise ModelError(f"{not_model}: it holds no {' or '.join(missing)}; the file is truncated or corrupt, or "
                         "another kind of zip")
    policy = data.get("policy_class") if isinstance(data, dict) else None
    module = policy.get("__module__") if isinstance(policy, dict) else None
    if module not in _POLICY_MODULES:
        raise ModelError(f"{path}: policy class from {module!r}; sparus-gym loads {', '.join(ALGOS)} models")
    return _POLICY_MODULES[module]


def load_model(path: str | Path, algo: str | None = None, **kwargs: Any) -> Any:
    """The SB3 model in zip ``path`` (which must be ``algo``'s, if given), loaded with SB3's ``load``
    keywords (``env``, ``device``…); a file that cannot be loaded is a :class:`ModelError` naming it."""
    path = Path(path)
    found = check_model_zip(path)
    if algo is not None and found != algo:
        raise ModelError(f"{path}: a {found} model, not {algo}")
    try:
        return algo_class(found).load(path, **kwargs)
    except Exception as exc:  # loading unpickles parts of the zip: whatever fails there is the file's
        raise ModelError(f"{path}: cannot be loaded: {type(exc).__name__}: {exc}") from exc


def read_vecnormalize(path: Path, space: gym.Space, user: str) -> Any:
    """The ``VecNormalize`` statistics in ``path``, not yet on an env (``set_venv``), checked against the
    observation ``space`` of ``user`` (who reads them, for the message): a file that is missing, corrupt,
    or for observations of another shape is a :class:`ModelError` naming it."""
    from stable_baselines3.common.vec_env import VecNormalize

    if not path.is_file():
        raise ModelError(f"{path}: no such VecNormalize statistics file")
    try:
        with open(path, "rb") as f:
            normalizer = pickle.load(f)
    except Exception as exc:  # a damaged pickle can fail in any of its reconstruction steps
        raise ModelError(f"{path}: not VecNormalize statistics: the file is truncated or corrupt "
                         f"({type(exc).__name__}: {exc})") from exc
    if not isinstance(normalizer, VecNormalize):
        raise ModelError(f"{path}: holds a {type(normalizer).__name__}, not VecNormalize statistics")
    theirs, ours = _shapes(normalizer.observation_space), _shapes(space)
    if theirs != ours:
        raise ModelError(f"{path}: VecNormalize statistics of observations shaped {theirs}, but {user} takes "
                         f"{ours}: they belong to another model or env config")
    return normalizer


def _shapes(space: gym.Space) -> Any:
    """The observation shape, or a Dict space's shapes by key: what the statistics are made for."""
    if isinstance(space, gym.spaces.Dict):
        return {k: s.shape for k, s in space.spaces.items()}
    return space.shape


def _no_model(path: Path) -> ModelError:
    """The error for a model that is not a file; in a training run folder, it says what the run holds."""
    what = "a folder, not a model zip" if path.is_dir() else "no such model file"
    run = path if path.is_dir() else path.parent
    if not (run / "config.yaml").is_file():
        return ModelError(f"{path}: {what}")
    held = sorted(p.name for p in run.glob("*.zip"))
    checkpoints = len(list(run.glob("checkpoints/*.zip")))
    held += [f"{checkpoints} checkpoint{'s' * (checkpoints != 1)} in checkpoints/"] if checkpoints else []
    unfinished = "" if (run / "final_model.zip").is_file() else (
        f"; the run did not finish: sparus-gym train --resume {run} continues it")
    return ModelError(f"{path}: {what}; the run folder {run} holds {', '.join(held) or 'no model'}{unfinished}")


def training_env_kwargs(path: str | Path) -> tuple[Path, dict[str, Any]] | None:
    """The env keywords of the training run that saved the model zip at ``path``, and the file they
    come from: the run's ``config.yaml``, beside the model or one folder up (``checkpoints/``,
    ``pretrain/``). None when the model lies in no run folder."""
    path = Path(path)
    for folder in (path.parent, path.parent.parent):
        file = folder / "config.yaml"
        if not file.is_file():
            continue
        try:
            data = yaml.safe_load(file.read_text())
        except (OSError, yaml.YAMLError) as exc:
            raise ModelError(f"{file}: cannot read the training config beside the model: {exc}") from None
        if not isinstance(data, dict) or "env_kwargs" not in data:
            continue  # some other config.yaml: not a training run's
        kwargs = data["env_kwargs"] if data["env_kwargs"] is not None else {}
        if not isinstance(kwargs, dict):
            raise ModelError(f"{file}: env_kwargs must be a mapping, got {kwargs!r}")
        return file, kwargs
    return None


def obs_mode_of(space: gym.Space) -> str:
    """The env's ``obs_mode`` that gives observations in ``space``."""
    from sparus_gym.envs.observation import DRIFT_FIELDS, NAV_FIELDS

    if isinstance(space, gym.spaces.Box):
        return "sectors"
    if isinstance(space, gym.spaces.Dict):
        keys = set(space.spaces) - {"assist"}  # the residual action modes' command
        for mode in ("image", "costmap"):  # a view and the navigation vector
            if keys == {mode, "nav"}:
                drift = space.spaces["nav"].shape == (len(NAV_FIELDS) + len(DRIFT_FIELDS),)
                return "costmap-drift" if mode == "costmap" and drift else mode
        if keys == {"sectors", "nav", "route"}:
            return "sectors-route"
        if keys == {"sectors", "nav", "route", "arcs"}:
            return "sectors-route-arcs"
    return "dict"


def action_mode_of(space: gym.Space) -> str:
    """The env's ``action_mode`` whose observations are in ``space``: a residual one shows the planner's
    command (``assist``)."""
    return "dwa-residual" if isinstance(space, gym.spaces.Dict) and "assist" in space.spaces else "direct"


class LearnedPolicy:
    """A trained SB3 model behind the predictor interface, normalising observations as in training.

    Every forward pass sees exactly :attr:`ROWS` observations (a batch is cut into chunks, the last
    padded): torch picks its matrix kernels by batch size, and 1 row or 8 give other last bits than
    16, which a long episode amplifies into another trajectory. With a fixed size an observation's
    action does not depend on how many episodes run beside it, so an evaluation on the batched env
    gives exactly the results of one episode at a time.

    Args:
        model: The SB3 model.
        normalizer: Its ``VecNormalize`` (statistics frozen), or None if it was trained without one.
    """

    ROWS = 16

    def __init__(self, model: Any, normalizer: Any | None = None) -> None:
        self.model = model
        self.normalizer = normalizer
        self.obs_mode = obs_mode_of(model.observation_space)
        self.action_mode = action_mode_of(model.observation_space)

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """The model's action for ``observation``, one or a batch (SB3 convention)."""
        if self.normalizer is not None:
            observation = self.normalizer.normalize_obs(observation)
        space = self.model.observation_space
        single = not is_batched(observation, space)
        obs = map_obs(observation, lambda a: a[None]) if single else observation
        n = len(next(iter(obs.values())) if isinstance(obs, dict) else obs)
        starts = np.ones(n, dtype=bool) if episode_start is None else np.asarray(episode_start, dtype=bool).reshape(n)
        actions, states = [], []
        for lo in range(0, n, self.ROWS):
            rows = min(self.ROWS, n - lo)
            chunk_obs = map_obs(obs, lambda a, lo=lo, rows=rows: _pad(a[lo : lo + rows], self.ROWS))
            chunk_start = _pad(starts[lo : lo + rows], self.ROWS, fill=True)
            # Recurrent states are (layers, envs, hidden): their env axis is the second.
            chunk_state = None if state is None else tuple(
                np.swapaxes(_pad(np.swapaxes(s, 0, 1)[lo : lo + rows], self.ROWS), 0, 1) for s in state)
            action, new_state = self.model.predict(chunk_obs, state=chunk_state, episode_start=chunk_start,
                                                   deterministic=deterministic)
            actions.append(action[:rows])
            if new_state is not None:
                states.append(tuple(s[:, :rows] for s in new_state))
        action = np.concatenate(actions)
        out_state = tuple(np.concatenate(parts, axis=1) for parts in zip(*states, strict=True)) if states else None
        return (action[0] if single else action), out_state

    def check_space(self, space: gym.Space) -> None:
        """Raise :class:`ModelError` unless the env's observation ``space`` is the model's."""
        if space != self.model.observation_space:
            raise ModelError(
                f"the model expects observations {self.model.observation_space} but the env gives {space}; "
                "evaluate with the env config it was trained with (--env-config)"
            )


def is_batched(observation: Any, space: gym.Space) -> bool:
    """Whether ``observation`` holds several observations of ``space`` (a leading env axis)."""
    first = observation[next(iter(space.spaces))] if isinstance(space, gym.spaces.Dict) else observation
    inner = space[next(iter(space.spaces))] if isinstance(space, gym.spaces.Dict) else space
    return np.ndim(first) == len(inner.shape or ()) + 1


def map_obs(obs: Any, fn: Any) -> Any:
    """``fn`` applied to an observation array, or to each array of a dict observation."""
    return {k: fn(v) for k, v in obs.items()} if isinstance(obs, dict) else fn(obs)


def _pad(rows: np.ndarray, size: int, fill: Any = 0) -> np.ndarray:
    """``rows`` padded with ``fill`` to ``size`` rows."""
    if len(rows) == size:
        return rows
    pad = np.full((size - len(rows), *rows.shape[1:]), fill, dtype=rows.dtype)
    return np.concatenate([rows, pad])


def vecnormalize_candidates(model: Path) -> list[Path]:
    """Where a model's ``VecNormalize`` statistics may be: beside it (this package's runs and SB3's
    checkpoints), or in a folder beside it (rl_zoo3's ``<run>/<env id>/vecnormalize.pkl``)."""
    return [vecnormalize_path(model), *sorted(model.parent.glob("*/vecnormalize.pkl"))]


def load_policy(path: str | Path, device: str = "cpu", vecnormalize: str | Path | bool | None = None
                ) -> LearnedPolicy:
    """Load a model zip (PPO, RecurrentPPO or SAC, told from the zip) with its observation statistics.

    A model trained with ``VecNormalize`` scored without its statistics sees observations on another
    scale and its score means nothing, and the zip does not say whether it had them. So with
    ``vecnormalize`` None they are looked for (:func:`vecnormalize_candidates`) and their absence is an
    error; a path gives them; False states the model was trained without normalisation.
    """
    path = Path(path)
    model = load_model(path, device=device)
    normalizer = None
    if vecnormalize is None:
        found = [c for c in vecnormalize_candidates(path) if c.is_file()]
        if not found:
            raise ModelError(
                f"{path}: no VecNormalize statistics found (looked for {vecnormalize_path(path).name} beside it and "
                "*/vecnormalize.pkl in its folder); a model trained with VecNormalize must be scored with them: "
                "give --vecnormalize PATH, or --no-vecnormalize if it was trained without")
        stats = found[0]
    elif vecnormalize is False:
        stats = None
    else:
        stats = Path(vecnormalize)  # type: ignore[arg-type]
    if stats is not None:
        normalizer = read_vecnormalize(stats, model.observation_space, f"the model {path}")
        normalizer.set_venv(_StatsOnly(model.observation_space, model.action_space))
        normalizer.training = False  # evaluation never updates the running statistics
    return LearnedPolicy(model, normalizer)


class _StatsOnly:
    """The least a ``VecNormalize`` needs to be loaded for its statistics alone."""

    num_envs = 1
    render_mode = None

    def __init__(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        self.observation_space = observation_space
        self.action_space = action_space
