"""A training run's lifecycle: start (or resume) an SB3 model on SparusMSIS-v0 from a
:class:`~sparus_gym.training.config.TrainConfig`, pretrain it, train with checkpoints and
validation, stop cleanly, summarise.

A run folder holds ``config.yaml`` (resolved), ``command.txt``, ``checkpoints/``, ``evaluations.csv``,
``best_model.zip`` and ``final_model.zip`` (each with ``*_vecnormalize.pkl`` when normalising),
TensorBoard logs in ``tb/`` and ``summary.json``.

A run stops early, saving a checkpoint that ``--resume`` continues from, on Ctrl-C or SIGTERM and when
an env worker raises or dies (the message names the worker and the cause). Interrupted while it starts
(the env workers start, the model is built), before its first step, a run saves nothing: a new run's
folder is removed, or was never made, so the same command starts it again; a resumed run's folder keeps
its checkpoints for the next ``--resume``. Damaged or missing files of a
run folder, a model or its statistics are a :class:`TrainingError` or a
:class:`~sparus_gym.evaluation.models.ModelError` naming the file and what is wrong, before any env worker starts.
"""

from __future__ import annotations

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
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import yaml

from sparus_gym.evaluation.models import (
    ModelError,
    algo_class,
    check_model_zip,
    load_model,
    read_vecnormalize,
    save_model,
    vecnormalize_path,
)

if TYPE_CHECKING:
    from sparus_gym.training.sb3 import EnvWorkerError
from sparus_gym.training.config import (
    ACTIVATIONS,
    TrainConfig,
    TrainingError,
    integral,
    load_train_config,
    parse_value,
)
from sparus_gym.training.validation import append_csv, best_score, validate, validation_score

__all__ = ["resume", "train"]


def _policy_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """Policy keywords from data: ``activation_fn`` is named (``tanh``, ``relu``…), never evaluated."""
    kwargs = dict(kwargs)
    if "activation_fn" in kwargs:
        import torch.nn as nn

        name = kwargs["activation_fn"]
        if name not in ACTIVATIONS:
            raise TrainingError(f"activation_fn must be one of {', '.join(ACTIVATIONS)}, got {name!r}")
        kwargs["activation_fn"] = getattr(nn, ACTIVATIONS[name])
    return kwargs


def _hyperparams(cfg: TrainConfig) -> dict[str, Any]:
    defaults = inspect.signature(algo_class(cfg.algo).__init__).parameters
    # An integer hyperparameter written 2048.0 or 2.048e3 is meant as an integer.
    hp = {k: integral(v) if isinstance(defaults[k].default, int) else v for k, v in cfg.hyperparams.items()}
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
    dies is an :class:`~sparus_gym.training.sb3.EnvWorkerError` naming it."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    from sparus_gym.training.sb3 import BatchedSubprocVecEnv, BatchedVecEnv, InProcessFaults, ReportingSubprocVecEnv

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
        from sparus_gym.agents import agent_files, agent_names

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


#: Set by a Ctrl-C or SIGTERM during a run. Python only prints an exception raised inside a weakref or
#: import-lock callback ("Exception ignored"), so a signal landing there would be lost; the run's
#: callback raises it again at the next step.
_SIGNALLED = threading.Event()


def _terminate(signum: int, frame: Any) -> None:
    _SIGNALLED.set()
    raise KeyboardInterrupt


def _signal_watch() -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class SignalWatch(BaseCallback):
        """Raises the interrupt a signal asked for, where the handler's own raise was swallowed."""

        def _on_step(self) -> bool:
            if _SIGNALLED.is_set():
                raise KeyboardInterrupt
            return True

    return SignalWatch()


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
            self.best = best_score(self.file)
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

    from sparus_gym.ticker import Ticker

    class ProgressLines(BaseCallback):
        def _on_training_start(self) -> None:
            self.ticker = Ticker(label, total, "steps", start=self.model.num_timesteps)

        def _on_step(self) -> bool:
            latest = evaluations.latest
            self.ticker.update(self.num_timesteps,
                               f"latest validation success {latest['success_rate']}" if latest else "")
            return True

    return ProgressLines()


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
    # from the start, so that while the run starts it leaves no half-made folder either. Both are
    # remembered, in case Python swallows the KeyboardInterrupt (see _SIGNALLED).
    if threading.current_thread() is not threading.main_thread():  # a sweep's trial: the sweep handles signals
        return _train(cfg, run, extra_callbacks, resume_from, report)
    _SIGNALLED.clear()
    previous = {s: signal.signal(s, _terminate) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return _train(cfg, run, [*extra_callbacks, _signal_watch()], resume_from, report)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _train(cfg: TrainConfig, run: Path, extra_callbacks: Sequence[Any], resume_from: Path | None,
           report: Callable[[dict[str, Any]], None] | None) -> int:
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    from sparus_gym.training.sb3 import EnvWorkerError

    created = not run.exists()
    model: Any = None
    start_steps, interrupted, fault = 0, False, None
    try:
        space = _check_env(cfg)
        # With the batched env in this process, simulation and learning take turns: the learner may use
        # every core. Env worker processes would compete with it for the cores instead.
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
            from sparus_gym.training.imitation import expert_anchor, pretrain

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
    from sparus_gym.training.sb3 import BatchedSubprocVecEnv, ReportingSubprocVecEnv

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
    best = best_score(run / "evaluations.csv")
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
