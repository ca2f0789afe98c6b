"""Training SB3 agents on SparusMSIS-v0 from YAML configs in the rl-baselines3-zoo style.

A config names the algorithm, the env and its keywords, the vectorisation, the policy, the
hyperparameters, optional ``VecNormalize``, the validation suites and the checkpoint period.
Overrides apply in one fixed order: the file, then ``--env-kwargs`` and ``--hyperparams``
(``key=value``, dotted keys reach nested mappings), then the flags ``--total-timesteps``,
``--n-envs`` and ``--seed``. Values are parsed as YAML data, never evaluated; numeric strings such as
``2e6`` or ``3e-4`` (which YAML 1.1 reads as strings) become numbers.

A run folder holds ``config.yaml`` (resolved), ``command.txt``, ``checkpoints/``, ``evaluations.csv``,
``best_model.zip`` and ``final_model.zip`` (each with ``*_vecnormalize.pkl`` when normalising),
TensorBoard logs in ``tb/`` and ``summary.json``.

A run stops early, saving a checkpoint that ``--resume`` continues from, on Ctrl-C or SIGTERM and when
an env worker raises or dies (the message names the worker and the cause). Interrupted while it starts
(the env workers start, the model is built), before its first step, a run saves nothing: a new run's
folder is removed, or was never made, so the same command starts it again; a resumed run's folder keeps
its checkpoints for the next ``--resume``. Damaged or missing files of a
run folder, a model or its statistics are a :class:`TrainingError` or a
:class:`~sparus_gym.models.ModelError` naming the file and what is wrong, before any env worker starts.
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import inspect
import json
import math
import os
import re
import shlex
import shutil
import signal
import sys
import threading
import time
import typing
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
import yaml

from .config import MAP_KEYS
from .evaluation import Target, run_batched
from .maps import FAMILIES
from .metrics import OUTCOMES
from .models import (
    ALGOS,
    LearnedPolicy,
    ModelError,
    algo_class,
    check_model_zip,
    load_model,
    read_vecnormalize,
    save_model,
    vecnormalize_path,
)
from .resources import shipped_file, shipped_names
from .validation import check_keys, check_type, yaml_mapping

if TYPE_CHECKING:
    from .sb3 import EnvWorkerError

__all__ = [
    "PretrainSettings",
    "TrainConfig",
    "TrainingError",
    "apply_overrides",
    "as_numbers",
    "load_train_config",
    "nest",
    "parse_assignments",
    "parse_value",
    "resume",
    "train",
    "validate",
    "validation_score",
]

_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}
_VEC_ENVS = ("batched", "subproc", "dummy")
_POLICIES = {"MlpPolicy", "MultiInputPolicy", "MlpLstmPolicy", "MultiInputLstmPolicy"}


class TrainingError(ValueError):
    """A training config or run folder that cannot be used, with the reason."""


@dataclass(frozen=True)
class EvalSettings:
    """Validation during training: success rate on fixed maps disjoint from training and test maps."""

    suites: tuple[str, ...] = tuple(f"{family}-val" for family in FAMILIES)  # shipped suites or suite YAMLs
    episodes: int = 20  # per suite, the first maps of each
    freq: int = 100_000  # env steps between evaluations (all envs together)


@dataclass(frozen=True)
class PretrainSettings:
    """Behaviour cloning, then DAgger rounds, from a scripted expert before PPO (see ``sparus_gym.imitation``)."""

    expert: str = "dwa"  # a baseline of sparus_gym.baselines
    steps: int = 20_000  # labels with the expert driving (behaviour cloning), all envs together
    round_steps: int = 20_000  # labels of each DAgger round
    beta: tuple[float, ...] = (0.5, 0.25, 0.0)  # one per DAgger round: probability the expert drives a step
    families: tuple[str, ...] = ()  # map families to collect on, env by env in turn (empty: the env's maps)
    n_envs: int = 32  # envs collecting at once
    workers: int = 1  # processes they are split over
    epochs: int = 10  # passes over all labels so far after each round
    batch_size: int = 256
    learning_rate: float = 1e-3
    value_epochs: int = 5  # passes fitting the value head to the collected returns (0: none)
    holdout: float = 0.1  # share of each round's envs whose labels measure the action error, not fitted
    anchor: float = 0.0  # weight of the expert's likelihood in PPO's first updates (0: none)
    anchor_steps: int = 1_000_000  # env steps over which that weight decays linearly to 0

    def __post_init__(self) -> None:
        from .baselines import BASELINES

        for f, hint in typing.get_type_hints(PretrainSettings).items():
            check_type(getattr(self, f), hint, f"pretrain.{f}", TrainingError)
        if self.expert not in BASELINES:
            raise TrainingError(f"pretrain.expert must be a baseline ({', '.join(BASELINES)}), got {self.expert!r}")
        for name in ("steps", "round_steps", "n_envs", "workers", "epochs", "batch_size"):
            if getattr(self, name) < 1:
                raise TrainingError(f"pretrain.{name} must be a positive integer, got {getattr(self, name)!r}")
        if not (math.isfinite(self.anchor) and self.anchor >= 0):
            raise TrainingError(f"pretrain.anchor must be a number of 0 or more, got {self.anchor!r}")
        if self.anchor_steps < 1:
            raise TrainingError(f"pretrain.anchor_steps must be a positive integer, got {self.anchor_steps!r}")
        if self.value_epochs < 0:
            raise TrainingError(f"pretrain.value_epochs must be 0 or more, got {self.value_epochs!r}")
        if self.workers > self.n_envs:
            raise TrainingError(f"pretrain.workers ({self.workers}) must not exceed pretrain.n_envs ({self.n_envs})")
        if not all(math.isfinite(b) and 0.0 <= b <= 1.0 for b in self.beta):
            raise TrainingError(f"pretrain.beta: each round's share must be in [0, 1], got {list(self.beta)}")
        unknown = [f for f in self.families if f not in FAMILIES]
        if unknown:
            raise TrainingError(f"pretrain.families: unknown {unknown}; families are {', '.join(FAMILIES)}")
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0):
            raise TrainingError(f"pretrain.learning_rate must be a positive number, got {self.learning_rate!r}")
        if not 0.0 < self.holdout < 1.0:
            raise TrainingError(f"pretrain.holdout must be in (0, 1), got {self.holdout!r}")


@dataclass(frozen=True)
class TrainConfig:
    """One training run; see ``configs/ppo/*.yaml``."""

    algo: str = "ppo"  # ppo, recurrent_ppo or sac
    env_id: str = "sparus_gym:SparusMSIS-v0"
    env_kwargs: dict[str, Any] = field(default_factory=dict)  # gym.make keywords (map, obs_mode, config sections)
    n_envs: int = 8
    # batched (one simulation core for all envs, see sparus_gym.sb3), subproc (one process per env) or dummy
    vec_env: str = "batched"
    workers: int = 1  # batched: processes the batch is split over (one per core lets the simulation use them all)
    total_timesteps: int = 1_000_000
    policy: str = "MlpPolicy"
    hyperparams: dict[str, Any] = field(default_factory=dict)  # keyword arguments of the algorithm
    normalize: dict[str, Any] | None = None  # VecNormalize keywords, or None for no normalisation
    eval: EvalSettings = EvalSettings()
    checkpoint_freq: int = 100_000  # env steps between checkpoints (all envs together)
    seed: int = 0
    init_from: str | None = None  # model zip or shipped agent whose weights (and statistics) start the run
    pretrain: PretrainSettings | None = None  # behaviour cloning and DAgger before PPO

    def __post_init__(self) -> None:
        for f, hint in typing.get_type_hints(TrainConfig).items():
            if f not in ("eval", "pretrain"):
                check_type(getattr(self, f), hint, f, TrainingError)
        if self.algo not in ALGOS:
            raise TrainingError(f"algo must be one of {', '.join(ALGOS)}, got {self.algo!r}")
        if self.vec_env not in _VEC_ENVS:
            raise TrainingError(f"vec_env must be one of {', '.join(_VEC_ENVS)}, got {self.vec_env!r}")
        if not isinstance(self.workers, int) or isinstance(self.workers, bool) or not 1 <= self.workers <= self.n_envs:
            raise TrainingError(f"workers must be an integer from 1 to n_envs ({self.n_envs}), got {self.workers!r}")
        if self.vec_env == "batched" and self.env_id not in ("SparusMSIS-v0", "sparus_gym:SparusMSIS-v0"):
            raise TrainingError(f"env_id {self.env_id!r}: vec_env batched runs SparusMSIS-v0 only; use subproc or "
                                "dummy for other envs")
        if self.workers > 1 and self.vec_env != "batched":
            raise TrainingError("workers applies to vec_env: batched; subproc runs one process per env already")
        if self.policy not in _POLICIES:
            raise TrainingError(f"policy must be one of {sorted(_POLICIES)}, got {self.policy!r}")
        for name in ("n_envs", "total_timesteps", "checkpoint_freq"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise TrainingError(f"{name} must be a positive integer, got {value!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise TrainingError(f"seed must be a non-negative integer, got {self.seed!r}")
        if self.eval.episodes < 1 or self.eval.freq < 1:
            raise TrainingError("eval.episodes and eval.freq must be positive")
        if self.pretrain is not None and self.algo != "ppo":
            raise TrainingError(f"pretrain fits a feed-forward PPO policy: algo must be ppo, got {self.algo!r}")
        signature = inspect.signature(algo_class(self.algo).__init__).parameters
        reserved = {"policy", "env", "seed", "tensorboard_log", "verbose", "device", "_init_setup_model"}
        valid = sorted(set(signature) - reserved - {"self"})
        check_keys(self.hyperparams, valid, where="hyperparams", what=f"{self.algo} hyperparameter",
                   error=TrainingError)
        for key, value in self.hyperparams.items():
            _check_hyperparam(key, value, signature[key].default)

    def to_dict(self) -> dict[str, Any]:
        """The config as plain data (what ``config.yaml`` holds)."""
        d = dataclasses.asdict(self)
        d["eval"]["suites"] = list(self.eval.suites)
        if self.pretrain is not None:
            d["pretrain"].update(beta=list(self.pretrain.beta), families=list(self.pretrain.families))
        return d


#: Ranges of the algorithms' numeric hyperparameters: (low, high, low included); None for no bound.
_RANGES: dict[str, tuple[float | None, float | None, bool]] = {
    "learning_rate": (0.0, None, False), "n_steps": (1, None, True), "batch_size": (1, None, True),
    "n_epochs": (1, None, True), "gamma": (0.0, 1.0, False), "gae_lambda": (0.0, 1.0, True),
    "clip_range": (0.0, None, False), "clip_range_vf": (0.0, None, False), "vf_coef": (0.0, None, True),
    "max_grad_norm": (0.0, None, False), "target_kl": (0.0, None, False), "buffer_size": (1, None, True),
    "learning_starts": (0, None, True), "tau": (0.0, 1.0, False), "gradient_steps": (-1, None, True),
    "sde_sample_freq": (-1, None, True), "stats_window_size": (1, None, True),
}
_SCHEDULED = ("learning_rate", "clip_range")  # may be the zoo's "lin_<start>"


def _check_hyperparam(key: str, value: Any, default: Any) -> None:
    """A hyperparameter of the type its algorithm's default has, inside its range: SB3 would take a
    junk value and fail, or train on nonsense, only once the run has started."""
    where = f"hyperparams.{key}"
    if key in _SCHEDULED and isinstance(value, str):
        if not (value.startswith("lin_") and isinstance(parse_value(value[4:]), int | float)):
            raise TrainingError(f"{where} must be a number or 'lin_<number>', got {value!r}")
        return
    if key == "policy_kwargs":
        if not isinstance(value, dict):
            raise TrainingError(f"{where} must be a mapping, got {value!r}")
        return
    if value is None and (default is None or key in ("clip_range_vf", "target_kl")):
        return
    if key == "ent_coef" and isinstance(value, str) and value.startswith("auto"):  # SAC's learned temperature
        return
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise TrainingError(f"{where} must be true or false, got {value!r}")
        return
    integral = isinstance(default, int) or (key in _RANGES and isinstance(_RANGES[key][0], int))
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if isinstance(default, int | float) or key in _RANGES:
        if not number or not math.isfinite(value) or (integral and value != int(value)):
            raise TrainingError(f"{where} must be {'an integer' if integral else 'a finite number'}, got {value!r}")
        low, high, closed = _RANGES.get(key, (None, None, True))
        if (low is not None and (value < low if closed else value <= low)) or (high is not None and value > high):
            bounds = f"{'[' if closed else '('}{'' if low is None else low}, {'' if high is None else high}]"
            raise TrainingError(f"{where} must be in {bounds}, got {value!r}")


def parse_value(text: str) -> Any:
    """A ``key=value`` right-hand side as data: YAML scalars, lists, mappings; ``2e6`` is a number."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise TrainingError(f"cannot parse value {text!r}: {exc}") from exc
    return as_numbers(value)


def as_numbers(value: Any) -> Any:
    """``value`` with numeric strings made numbers (integral values as ``int``), recursively."""
    if isinstance(value, str) and _NUMBER.match(value):
        number = float(value)
        return int(number) if number.is_integer() and abs(number) < 2**53 else number
    if isinstance(value, dict):
        return {k: as_numbers(v) for k, v in value.items()}
    if isinstance(value, list):
        return [as_numbers(v) for v in value]
    return value


def parse_assignments(items: Sequence[str], what: str) -> dict[str, Any]:
    """``["a=1", "b.c=x"]`` → ``{"a": 1, "b": {"c": "x"}}``."""
    pairs = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise TrainingError(f"{what} takes key=value pairs, got {item!r}")
        pairs[key] = parse_value(text)
    return nest(pairs, what)


def nest(assignments: dict[str, Any], what: str) -> dict[str, Any]:
    """``{"a": 1, "b.c": "x"}`` → ``{"a": 1, "b": {"c": "x"}}``: dotted keys reach nested mappings."""
    out: dict[str, Any] = {}
    for key, value in assignments.items():
        node = out
        *parents, leaf = key.split(".")
        for p in parents:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise TrainingError(f"{what}: {key!r} sets inside a value that is not a mapping")
        node[leaf] = value
    return out


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _integral(value: Any) -> Any:
    """Counts written as ``2e6`` or ``2000000.0`` are integers; anything else is left to validation."""
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _from_dict(data: dict[str, Any], source: str) -> TrainConfig:
    check_keys(data, [f.name for f in dataclasses.fields(TrainConfig)], where=source, error=TrainingError)
    data = dict(data)
    for name in ("n_envs", "workers", "total_timesteps", "checkpoint_freq", "seed"):
        if name in data:
            data[name] = _integral(data[name])
    if "eval" in data:
        data["eval"] = _eval_settings(data["eval"], source)
    if data.get("pretrain") is not None:
        data["pretrain"] = _pretrain_settings(data["pretrain"], source)
    for name in ("env_kwargs", "hyperparams"):
        if name in data and not isinstance(data[name], dict):
            raise TrainingError(f"{source}: {name} must be a mapping")
    normalize = data.get("normalize")
    if isinstance(normalize, bool):  # true: VecNormalize's defaults
        data["normalize"] = {} if normalize else None
    elif normalize is not None and not isinstance(normalize, dict):
        raise TrainingError(f"{source}: normalize must be a mapping of VecNormalize keywords, true or false")
    try:
        return TrainConfig(**data)
    except TrainingError as exc:
        raise TrainingError(f"{source}: {exc}") from exc


def _eval_settings(ev: Any, source: str) -> EvalSettings:
    if not isinstance(ev, dict):
        raise TrainingError(f"{source}: eval must be a mapping")
    valid = [f.name for f in dataclasses.fields(EvalSettings)]
    check_keys(ev, valid, where=source, what="eval key", error=TrainingError)
    ev = {k: _integral(v) for k, v in ev.items()}
    try:
        for f, hint in typing.get_type_hints(EvalSettings).items():
            if f in ev:
                ev[f] = check_type(ev[f], hint, f"eval.{f}", TrainingError)
    except TrainingError as exc:
        raise TrainingError(f"{source}: {exc}") from exc
    return EvalSettings(**ev)


def _pretrain_settings(pre: Any, source: str) -> PretrainSettings:
    if not isinstance(pre, dict):
        raise TrainingError(f"{source}: pretrain must be a mapping")
    valid = [f.name for f in dataclasses.fields(PretrainSettings)]
    check_keys(pre, valid, where=f"{source}: pretrain", what="pretrain key", error=TrainingError)
    pre = {k: _integral(v) if k not in ("learning_rate", "holdout", "anchor") else v for k, v in pre.items()}
    for key in ("beta", "families"):
        if isinstance(pre.get(key), list):
            pre[key] = tuple(pre[key])
    try:
        return PretrainSettings(**pre)
    except TrainingError as exc:
        raise TrainingError(f"{source}: {exc}") from exc


def _read_yaml(spec: str | Path) -> tuple[dict[str, Any], str]:
    path = Path(spec)
    if not path.suffix and not path.exists():
        shipped = shipped_file("ppo", str(spec))
        if shipped is None:
            raise TrainingError(f"no config file {spec!r} and no shipped config of that name ({shipped_names('ppo')})")
        text, source = shipped.read_text(), f"configs/ppo/{spec}.yaml"
    else:
        try:
            text, source = path.read_text(), str(path)
        except OSError as exc:
            raise TrainingError(f"{path}: cannot read the training config ({exc.strerror})") from exc
    return as_numbers(yaml_mapping(text, source, TrainingError, empty=True)), source


def apply_overrides(
    data: dict[str, Any],
    env_kwargs: dict[str, Any] | None = None,
    hyperparams: dict[str, Any] | None = None,
    **flags: Any,
) -> dict[str, Any]:
    """``data`` with the overrides applied in the documented order: kwargs mappings, then flags."""
    out = copy.deepcopy(data)
    if env_kwargs:
        out["env_kwargs"] = _merge(out.get("env_kwargs") or {}, env_kwargs)
    if hyperparams:
        out["hyperparams"] = _merge(out.get("hyperparams") or {}, hyperparams)
    out.update({k: as_numbers(v) for k, v in flags.items() if v is not None})
    return out


def load_train_config(spec: str | Path, settings: dict[str, Any] | None = None, **overrides: Any) -> TrainConfig:
    """The config in file (or shipped name) ``spec``, with the nested mapping ``settings`` merged into
    it (a sweep's values) and then ``overrides`` (see :func:`apply_overrides`)."""
    data, source = _read_yaml(spec)
    if settings:
        data = _merge(data, as_numbers(settings))
    return _from_dict(apply_overrides(data, **overrides), source)


# -- running -------------------------------------------------------------------------------------


def _policy_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """Policy keywords from data: ``activation_fn`` is named (``tanh``, ``relu``…), never evaluated."""
    kwargs = dict(kwargs)
    if "activation_fn" in kwargs:
        import torch.nn as nn

        name = kwargs["activation_fn"]
        if name not in _ACTIVATIONS:
            raise TrainingError(f"activation_fn must be one of {', '.join(_ACTIVATIONS)}, got {name!r}")
        kwargs["activation_fn"] = getattr(nn, _ACTIVATIONS[name])
    return kwargs


def _hyperparams(cfg: TrainConfig) -> dict[str, Any]:
    defaults = inspect.signature(algo_class(cfg.algo).__init__).parameters
    # An integer hyperparameter written 2048.0 or 2.048e3 is meant as an integer.
    hp = {k: _integral(v) if isinstance(defaults[k].default, int) else v for k, v in cfg.hyperparams.items()}
    for key in ("learning_rate", "clip_range"):
        value = hp.get(key)
        if isinstance(value, str) and value.startswith("lin_"):  # the zoo's linear schedule, "lin_3e-4"
            start = parse_value(value[4:])
            if not isinstance(start, int | float):
                raise TrainingError(f"{key}: 'lin_' must be followed by a number, got {value!r}")
            from stable_baselines3.common.utils import LinearSchedule

            hp[key] = LinearSchedule(float(start), 0.0, 1.0)
    if "policy_kwargs" in hp:
        hp["policy_kwargs"] = _policy_kwargs(hp["policy_kwargs"])
    return hp


def _check_env(cfg: TrainConfig) -> gym.Space:
    """Make one env in this process so bad env keywords fail before any worker starts."""
    import sparus_gym  # noqa: F401 (registers the env)

    try:
        env = gym.make(cfg.env_id, **cfg.env_kwargs)
    except (ValueError, TypeError, gym.error.Error) as exc:
        raise TrainingError(f"env_kwargs: {exc}") from exc
    space = env.observation_space
    # One reset and step compile (or load from numba's cache) every kernel this config uses, here,
    # before any worker starts: workers then only read the cache.
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()
    dict_obs = isinstance(space, gym.spaces.Dict)
    if dict_obs != cfg.policy.startswith("MultiInput"):
        need = "MultiInputPolicy" if dict_obs else "MlpPolicy"
        raise TrainingError(f"policy {cfg.policy} does not read {type(space).__name__} observations; use {need}")
    return space


def _make_vec_env(cfg: TrainConfig, seed: int) -> Any:
    """The training envs, seeded from ``seed``; whichever the kind, an env that raises or a worker that
    dies is an :class:`~sparus_gym.sb3.EnvWorkerError` naming it."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    from .sb3 import BatchedSubprocVecEnv, BatchedVecEnv, InProcessFaults, ReportingSubprocVecEnv

    if cfg.vec_env == "batched":
        venv = (BatchedSubprocVecEnv(cfg.n_envs, cfg.workers, **cfg.env_kwargs) if cfg.workers > 1
                else InProcessFaults(BatchedVecEnv(cfg.n_envs, **cfg.env_kwargs)))
        venv.seed(seed)
        return VecMonitor(venv)
    if cfg.vec_env == "subproc":
        return make_vec_env(cfg.env_id, cfg.n_envs, seed, env_kwargs=cfg.env_kwargs,
                            vec_env_cls=ReportingSubprocVecEnv, vec_env_kwargs={"start_method": "spawn"})
    return InProcessFaults(make_vec_env(cfg.env_id, cfg.n_envs, seed, env_kwargs=cfg.env_kwargs,
                                        vec_env_cls=DummyVecEnv))


def _start_model(cfg: TrainConfig, run: Path, resume_from: Path | None, space: gym.Space) -> Any:
    """A new model, one loaded from ``cfg.init_from`` (fine-tuning) or from checkpoint ``resume_from``,
    on fresh envs wrapped in ``VecNormalize`` (with the loaded model's statistics where it has them).

    The files are checked against the env's observation ``space`` before any env worker starts.
    """
    from stable_baselines3.common.vec_env import VecNormalize

    start, steps = resume_from, 0
    if resume_from is not None:
        # Fresh env seeds after the checkpoint, so the continued run does not replay the first maps.
        steps = int(re.fullmatch(r"rl_model_(\d+)_steps\.zip", resume_from.name).group(1))  # type: ignore[union-attr]
        _check_checkpoint(run, resume_from)
    elif cfg.init_from is not None:
        from .agents import agent_files, agent_names

        start = agent_files(cfg.init_from)["model"] if cfg.init_from in agent_names() else Path(cfg.init_from)
        if not start.is_file():
            raise TrainingError(f"init_from: no model file {start}")
        check_model_zip(start)
    stats = None
    if cfg.normalize is not None and start is not None:
        path = vecnormalize_path(start)
        if resume_from is not None and not path.is_file():
            raise TrainingError(f"{path}: missing; the run normalises observations (normalize in its config), so "
                                f"checkpoint {start.name} cannot go on without its statistics")
        if path.is_file():
            stats = read_vecnormalize(path, space, "the env the training config makes")
    venv = _make_vec_env(cfg, cfg.seed + steps)
    try:
        if stats is not None:
            stats.set_venv(venv)
            stats.training = True
            venv = stats
        elif cfg.normalize is not None:
            venv = VecNormalize(venv, **cfg.normalize)
        made = {"env": venv, "tensorboard_log": str(run / "tb"), "device": "cpu"}
        if start is None:
            return algo_class(cfg.algo)(cfg.policy, seed=cfg.seed, verbose=0, **made, **_hyperparams(cfg))
        if resume_from is not None:
            return load_model(resume_from, cfg.algo, **made)
        # Fine-tuning: the config's hyperparameters replace the stored ones; the step count starts again from 0.
        model = load_model(start, cfg.algo, **made, **_hyperparams(cfg))
        model.set_random_seed(cfg.seed)
        model.num_timesteps = 0
        return model
    except BaseException:  # a model that could not be made, or a Ctrl-C: stop the workers started for it
        _close(venv, stopped=True)
        raise


def _check_checkpoint(run: Path, checkpoint: Path) -> None:
    """Raise :class:`TrainingError` if ``checkpoint`` is damaged, saying how to go back to an earlier one."""
    try:
        check_model_zip(checkpoint)
    except ModelError as exc:
        earlier = len(list((run / "checkpoints").glob("rl_model_*_steps.zip"))) > 1
        hint = "; delete it and its statistics to resume from the checkpoint before it" if earlier else ""
        raise TrainingError(f"{exc}{hint}") from exc


def _terminate(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


@contextmanager
def _deaf_to_interrupts() -> Iterator[None]:
    """SIGINT and SIGTERM ignored inside: a second Ctrl-C while a run saves and closes would leave
    half-written files, such as a checkpoint that is the only way to go on."""
    if threading.current_thread() is not threading.main_thread():  # signals reach the main thread only
        yield
        return
    previous = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _eval_callback(cfg: TrainConfig, run: Path, clock: Callable[[], float],
                   report: Callable[[dict[str, Any]], None] | None) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class SuiteEvalCallback(BaseCallback):
        """Every ``freq`` steps, run the deterministic policy on the validation maps through the
        evaluation loop; log the rates, append them to ``evaluations.csv`` and keep the best model
        (highest success rate, then fewest collisions, then highest mean reward)."""

        def __init__(self) -> None:
            super().__init__()
            self.file = run / "evaluations.csv"
            self.best = _best_so_far(self.file)
            self.last = 0
            self.latest: dict[str, Any] | None = None  # the last validation's row

        def _init_callback(self) -> None:
            self.last = self.model.num_timesteps  # a resumed run does not evaluate on its first step

        def _on_training_start(self) -> None:
            # A pretrained policy is a candidate for the best model before PPO changes it.
            if cfg.pretrain is not None and self.model.num_timesteps == 0:
                self.evaluate()

        def _on_step(self) -> bool:
            if self.num_timesteps - self.last >= cfg.eval.freq:
                self.last = self.num_timesteps
                self.evaluate()
            return True

        def evaluate(self) -> dict[str, Any]:
            row: dict[str, Any] = {"timesteps": self.num_timesteps, "time_s": round(clock(), 1),
                                   **validate(self.model, cfg)}
            for k, v in row.items():
                if k != "timesteps":
                    self.logger.record(f"eval/{k}", v)
            score = validation_score(row)
            row["best"] = self.best is None or score > self.best
            if row["best"]:
                self.best = score
                save_model(self.model, run / "best_model.zip")
            append_csv(self.file, row)
            self.latest = row
            if report is not None:
                report(row)
            return row

    return SuiteEvalCallback()


def _progress_lines(label: str, total: int, evaluations: Any) -> Any:
    """A callback printing ``label``'s steps, steps/s, ETA and latest validation success rate now and
    then (see :mod:`sparus_gym.ticker`): the progress of a run whose output goes to a log."""
    from stable_baselines3.common.callbacks import BaseCallback

    from .ticker import Ticker

    class ProgressLines(BaseCallback):
        def _on_training_start(self) -> None:
            self.ticker = Ticker(label, total, "steps", start=self.model.num_timesteps)

        def _on_step(self) -> bool:
            latest = evaluations.latest
            self.ticker.update(self.num_timesteps,
                               f"latest validation success {latest['success_rate']}" if latest else "")
            return True

    return ProgressLines()


def validate(model: Any, cfg: TrainConfig) -> dict[str, Any]:
    """Rates of ``model``'s deterministic policy on the validation suites of ``cfg``: success and
    collisions per suite and over all, and the mean episode reward."""
    policy = LearnedPolicy(model, model.get_vec_normalize_env())
    # The suites fix the maps; the rest of the training env's config applies.
    env_config = {k: v for k, v in cfg.env_kwargs.items() if k not in MAP_KEYS}
    row: dict[str, Any] = {}
    results = []
    for suite in cfg.eval.suites:
        # Episode i of a suite uses its i-th map and seed i, as `sparus-gym evaluate --seed 0`.
        rs = run_batched(policy, "training", Target("suite", suite), list(range(cfg.eval.episodes)), 0, env_config)
        name = Path(suite).stem
        row[f"{name}_success_rate"] = _rate(rs, "success")
        row[f"{name}_collision_rate"] = _rate(rs, "collision")
        results += rs
    row["success_rate"] = _rate(results, "success")
    row["collision_rate"] = _rate(results, "collision")
    row["mean_reward"] = round(float(np.mean([r.total_reward for r in results])), 3)
    return row


def _rate(results: list[Any], outcome: str) -> float:
    assert outcome in OUTCOMES
    return round(sum(r.outcome == outcome for r in results) / len(results), 4)


def validation_score(row: dict[str, Any]) -> tuple[float, float, float]:
    """How validations rank (higher is better): success rate, then fewer collisions, then mean reward."""
    return float(row["success_rate"]), -float(row["collision_rate"]), float(row["mean_reward"])


def _best_so_far(file: Path) -> tuple[float, float, float] | None:
    if not file.is_file():
        return None
    with open(file) as f:
        rows = list(csv.DictReader(f))
    try:
        scores = [validation_score(r) for r in rows]
    except (KeyError, TypeError, ValueError) as exc:
        raise TrainingError(f"{file}: damaged: a row lacks the rates or a rate is not a number "
                            f"({type(exc).__name__}: {exc})") from exc
    return max(scores) if scores else None


def append_csv(file: Path, row: dict[str, Any]) -> None:
    """Append ``row`` to CSV ``file``, with a header if the file is new."""
    new = not file.is_file()
    with open(file, "a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(row))
        if new:
            writer.writeheader()
        writer.writerow(row)


def _latest_checkpoint(run: Path) -> Path | None:
    found = [(int(m.group(1)), p) for p in (run / "checkpoints").glob("rl_model_*_steps.zip")
             if (m := re.fullmatch(r"rl_model_(\d+)_steps\.zip", p.name))]
    return max(found)[1] if found else None


def train(cfg: TrainConfig, run: Path, extra_callbacks: Sequence[Any] = (), resume_from: Path | None = None,
          report: Callable[[dict[str, Any]], None] | None = None) -> int:
    """Train ``cfg`` into run folder ``run`` (or continue from checkpoint ``resume_from``); ``report``
    gets each validation's row of ``evaluations.csv`` (a sweep's progress).

    Returns 0 when training completes, 130 when interrupted by Ctrl-C or SIGTERM and 1 when an env
    worker raised or died (a checkpoint is saved first in both, unless the interrupt came before the
    first step: then nothing is saved, and the folder of a new run is removed).
    """
    # SIGTERM (a batch scheduler's notice, `kill`) stops the run like Ctrl-C: checkpoint, summary, exit;
    # from the start, so that while the run starts it leaves no half-made folder either.
    if threading.current_thread() is not threading.main_thread():  # a sweep's trial: the sweep handles signals
        return _train(cfg, run, extra_callbacks, resume_from, report)
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return _train(cfg, run, extra_callbacks, resume_from, report)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _train(cfg: TrainConfig, run: Path, extra_callbacks: Sequence[Any], resume_from: Path | None,
           report: Callable[[dict[str, Any]], None] | None) -> int:
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    from .sb3 import EnvWorkerError

    created = not run.exists()
    model: Any = None
    start_steps, interrupted, fault = 0, False, None
    try:
        space = _check_env(cfg)
        # With the batched env in this process, simulation and learning take turns: the learner may use
        # every core (measured: 2,943 against 2,621 steps/s on 2 cores). Env worker processes would
        # compete with it for the cores instead.
        in_process = cfg.vec_env == "batched" and cfg.workers == 1
        # A process given a share of the cores (a sweep's trial: Ray sets OMP_NUM_THREADS) keeps to it.
        cores = int(os.environ.get("OMP_NUM_THREADS") or 0) or os.cpu_count() or 1
        torch.set_num_threads(cores if in_process else 1)
        # The run folder's files are read before any env worker starts (t0 is set as learning starts).
        earlier = _training_wall(run)  # of the sessions before a resume
        evaluations = _eval_callback(cfg, run, lambda: earlier + time.time() - t0, report)
        try:
            model = _start_model(cfg, run, resume_from, space)
        except EnvWorkerError as exc:
            raise TrainingError(f"the envs did not start: {exc}") from exc
        # A new run (fine-tuned or not) counts its steps from 0; a resumed one goes on from its checkpoint.
        start_steps = model.num_timesteps
        if cfg.total_timesteps - start_steps < cfg.eval.freq and cfg.pretrain is None:
            print(f"warning: {cfg.total_timesteps - start_steps} steps to train, fewer than eval.freq "
                  f"({cfg.eval.freq}): the run will not validate, and best_model.zip will be the final model "
                  "(lower it with --eval freq=N)", file=sys.stderr)
        # Written once the envs run, so that a run that cannot start leaves no folder to be resumed.
        run.mkdir(parents=True, exist_ok=True)
        (run / "config.yaml").write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
        with open(run / "command.txt", "a") as f:
            # Quoted and named as the console script (python -m sparus_gym is the same program), so that the
            # line can be pasted back into a shell wherever the package is installed.
            f.write(shlex.join(["sparus-gym", *sys.argv[1:]]) + "\n")
        checkpoints = CheckpointCallback(max(cfg.checkpoint_freq // cfg.n_envs, 1), str(run / "checkpoints"),
                                         save_vecnormalize=True)
        t0 = time.time()
        anchor: list[Any] = []
        if cfg.pretrain is not None:
            from .imitation import expert_anchor, pretrain

            if resume_from is None:
                pretrain(model, cfg.pretrain, cfg.env_kwargs, cfg.seed, run / "pretrain", lambda m: validate(m, cfg))
            if cfg.pretrain.anchor > 0:
                anchor.append(expert_anchor(run / "pretrain", cfg.pretrain.anchor, cfg.pretrain.anchor_steps,
                                            cfg.pretrain.batch_size, cfg.seed + start_steps))
        bar = _has_progress_bar()
        # A sweep's trials leave their progress to the sweep's own lines.
        lines = [] if bar or report is not None else [_progress_lines(f"train {run.name}", cfg.total_timesteps,
                                                                      evaluations)]
        callbacks = CallbackList([checkpoints, evaluations, *anchor, *extra_callbacks, *lines])
        model.learn(cfg.total_timesteps - start_steps, callback=callbacks, tb_log_name="ppo",
                    reset_num_timesteps=resume_from is None, progress_bar=bar)
    except KeyboardInterrupt:
        interrupted = True
    except EnvWorkerError as exc:
        fault = exc
    with _deaf_to_interrupts():
        if interrupted and (model is None or model.num_timesteps == start_steps):
            return _interrupted_start(model, run, created, resume_from is not None)
        wall = time.time() - t0
        stopped = interrupted or fault is not None
        if stopped:
            _stop(model, run, fault)
        else:
            save_model(model, run / "final_model.zip")
            if not (run / "best_model.zip").exists():
                save_model(model, run / "best_model.zip")
        summary = _summary(run, model.num_timesteps, model.num_timesteps - start_steps, wall, interrupted, fault)
        print(summary["line"])
        _close(model.get_env(), stopped)
    return 130 if interrupted else 1 if fault is not None else 0


def _pretrained(run: Path) -> int:
    """How many rounds of pretraining the run folder holds complete (``--resume`` goes on after them)."""
    return len(list((run / "pretrain").glob("round_*.zip")))


def _interrupted_start(model: Any, run: Path, created: bool, resumed: bool) -> int:
    """Stop a run interrupted before its first PPO step (``model`` is None before it is built); a
    folder holding nothing trained is removed, so that the same command can start the run again."""
    if model is not None:
        _close(model.get_env(), stopped=True)
    rounds = _pretrained(run)
    if rounds:
        print(f"interrupted while pretraining: {rounds} round(s) of it saved in {run / 'pretrain'}; continue: "
              f"sparus-gym train --resume {run}")
        return 130
    if resumed:
        folder = f"run folder {run} keeps its checkpoints; continue: sparus-gym train --resume {run}"
    elif not created:
        folder = f"run folder {run} left as it was"
    elif run.exists():
        shutil.rmtree(run)
        folder = f"run folder {run} removed"
    else:
        folder = f"run folder {run} not created"
    print(f"interrupted while starting: nothing was trained; {folder}")
    return 130


def _stop(model: Any, run: Path, fault: EnvWorkerError | None) -> None:
    """Save a checkpoint of a run stopped before its end (by an interrupt, or an env worker's ``fault``)
    and say how to go on; a fault goes to stderr after the worker's traceback, if it raised."""
    path = run / "checkpoints" / f"rl_model_{model.num_timesteps}_steps.zip"
    save_model(model, path)
    went = f"interrupted at {model.num_timesteps} steps" if fault is None else (
        f"stopped at {model.num_timesteps} steps: {fault}")
    if fault is not None:
        print(fault.details, end="", file=sys.stderr)
    print(f"{went}; saved {path}; continue: sparus-gym train --resume {run}",
          file=sys.stdout if fault is None else sys.stderr)


def _close(venv: Any, stopped: bool) -> None:
    """Close the envs; after an interrupt or a fault, stop the workers instead: the interrupt may have
    come between two workers' replies, and a polite close would wait for a reply that was already read
    (or from a worker that is gone)."""
    from .sb3 import BatchedSubprocVecEnv, ReportingSubprocVecEnv

    inner = venv
    while not isinstance(inner, ReportingSubprocVecEnv | BatchedSubprocVecEnv) and hasattr(inner, "venv"):
        inner = inner.venv
    if stopped and isinstance(inner, ReportingSubprocVecEnv | BatchedSubprocVecEnv):
        inner.terminate()
        return
    venv.close()


def _training_wall(run: Path) -> float:
    """The wall time of the run's sessions so far; a damaged ``summary.json`` is a :class:`TrainingError`."""
    file = run / "summary.json"
    if not file.is_file():
        return 0.0
    try:
        return float(sum(s["wall_s"] for s in json.loads(file.read_text())["sessions"]))
    except (KeyError, TypeError, ValueError) as exc:
        raise TrainingError(f"{file}: damaged: not a run summary with the wall time of each session "
                            f"({type(exc).__name__}: {exc}); repair or delete it") from exc


def _summary(run: Path, steps: int, new_steps: int, wall: float, interrupted: bool, fault: EnvWorkerError | None
             ) -> dict[str, Any]:
    file = run / "summary.json"
    previous = json.loads(file.read_text()) if file.is_file() else {"sessions": []}
    previous["sessions"].append({"steps": steps, "new_steps": new_steps, "wall_s": round(wall, 1),
                                 "steps_per_s": round(new_steps / wall, 1) if wall > 0 else None,
                                 "interrupted": interrupted, "fault": None if fault is None else str(fault)})
    best = _best_so_far(run / "evaluations.csv")
    total_wall = sum(s["wall_s"] for s in previous["sessions"])
    previous.update(steps=steps, wall_s=round(total_wall, 1), best_success_rate=best[0] if best else None)
    rate = sum(s["new_steps"] for s in previous["sessions"]) / total_wall if total_wall > 0 else math.nan
    tag = " [interrupted]" if interrupted else " [stopped by an env fault]" if fault is not None else ""
    previous["line"] = (f"{run.name}: {steps} steps in {total_wall / 60:.1f} min ({rate:.0f} steps/s), best validation "
                        f"success rate {best[0] if best else 'n/a'}{tag}")
    file.write_text(json.dumps(previous, indent=2))
    return previous


def _has_progress_bar() -> bool:
    try:
        import rich  # noqa: F401
        import tqdm  # noqa: F401
    except ImportError:
        return False
    return sys.stderr.isatty()


def resume(run: Path, extra_callbacks: Sequence[Any] = (), report: Callable[[dict[str, Any]], None] | None = None
           ) -> int:
    """Continue the run in folder ``run`` from its latest checkpoint, with the same step count
    (``report`` as for :func:`train`)."""
    if not run.is_dir():
        raise TrainingError(f"{run}: no such run folder")
    if not (run / "config.yaml").is_file():
        raise TrainingError(f"{run}: not a run folder: config.yaml, the config it trains with, is missing")
    cfg = load_train_config(run / "config.yaml")
    if (run / "final_model.zip").is_file():
        raise TrainingError(f"{run}: the run is complete (final_model.zip exists); raise total_timesteps in a new run")
    checkpoint = _latest_checkpoint(run)
    if checkpoint is None and cfg.pretrain is not None and _pretrained(run):
        return train(cfg, run, extra_callbacks, report=report)  # pretraining goes on after its last complete round
    if checkpoint is None:
        raise TrainingError(f"{run}: no checkpoint to resume from in {run / 'checkpoints'}")
    return train(cfg, run, extra_callbacks, resume_from=checkpoint, report=report)
