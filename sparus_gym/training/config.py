"""Training configs in the rl-baselines3-zoo style: the YAML file, its overrides and their checks.

A config names the algorithm, the env and its keywords, the vectorisation, the policy, the
hyperparameters, optional ``VecNormalize``, the validation suites and the checkpoint period.
Overrides apply in one fixed order: the file, then ``--env-kwargs`` and ``--hyperparams``
(``key=value``, dotted keys reach nested mappings), then the flags ``--total-timesteps``,
``--n-envs`` and ``--seed``. Values are parsed as YAML data, never evaluated; numeric strings such as
``2e6`` or ``3e-4`` (which YAML 1.1 reads as strings) become numbers.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
import math
import re
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from sparus_gym.checks import check_keys, check_type, merged, yaml_mapping
from sparus_gym.evaluation.models import ALGOS, algo_class
from sparus_gym.maps import FAMILIES, TRAINING_FAMILIES
from sparus_gym.resources import shipped_file, shipped_names

__all__ = ["EvalSettings", "PretrainSettings", "TrainConfig", "TrainingError", "apply_overrides", "as_numbers",
           "load_train_config", "nest", "parse_assignments", "parse_value"]


_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU"}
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
    """Behaviour cloning, then DAgger rounds, from a scripted expert before PPO
    (:mod:`sparus_gym.training.imitation`)."""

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
        from sparus_gym.baselines import BASELINES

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
        generated = (*FAMILIES, *TRAINING_FAMILIES)
        unknown = [f for f in self.families if f not in generated]
        if unknown:
            raise TrainingError(f"pretrain.families: unknown {unknown}; families are {', '.join(generated)}")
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
    # batched (one simulation core for all envs, see sparus_gym.training.sb3), subproc (one process per env) or dummy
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


def integral(value: Any) -> Any:
    """Counts written as ``2e6`` or ``2000000.0`` are integers; anything else is left to validation."""
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _from_dict(data: dict[str, Any], source: str) -> TrainConfig:
    check_keys(data, [f.name for f in dataclasses.fields(TrainConfig)], where=source, error=TrainingError)
    data = dict(data)
    for name in ("n_envs", "workers", "total_timesteps", "checkpoint_freq", "seed"):
        if name in data:
            data[name] = integral(data[name])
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
    ev = {k: integral(v) for k, v in ev.items()}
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
    pre = {k: integral(v) if k not in ("learning_rate", "holdout", "anchor") else v for k, v in pre.items()}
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
        out["env_kwargs"] = merged(copy.deepcopy(out.get("env_kwargs") or {}), env_kwargs)
    if hyperparams:
        out["hyperparams"] = merged(copy.deepcopy(out.get("hyperparams") or {}), hyperparams)
    out.update({k: as_numbers(v) for k, v in flags.items() if v is not None})
    return out


def load_train_config(spec: str | Path, settings: dict[str, Any] | None = None, **overrides: Any) -> TrainConfig:
    """The config in file (or shipped name) ``spec``, with the nested mapping ``settings`` merged into
    it (a sweep's values) and then ``overrides`` (see :func:`apply_overrides`)."""
    data, source = _read_yaml(spec)
    if settings:
        data = merged(copy.deepcopy(data), as_numbers(settings))
    return _from_dict(apply_overrides(data, **overrides), source)
