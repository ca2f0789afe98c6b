"""Sweeps of training runs on Ray Tune: ``sparus-gym tune --config configs/tune/<name>.yaml``.

A search-space file names a base training config, overrides for every trial, the parameters to
search (dotted keys of the training config, each with one distribution), the seeds, the number of
samples, the metric (a validation rate), a scheduler (ASHA or none) and a searcher (random or
Optuna). Each trial is :func:`sparus_gym.training.run.train` on its own run folder — resumable with
``sparus-gym train --resume`` and evaluable like any run — and reports every validation to Tune.
The sweep folder holds ``runs/<trial>/``, Tune's own records, ``results.csv`` (one line per trial),
``best-config.yaml`` (the best trial's resolved training config, ready for ``sparus-gym train
--config``) and ``validation.png`` (every trial's validation curve).
"""

from __future__ import annotations

import csv
import dataclasses
import math
import shutil
import time
import typing
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sparus_gym.checks import check_keys, check_type, yaml_mapping
from sparus_gym.resources import shipped_file, shipped_names
from sparus_gym.ticker import on_terminal
from sparus_gym.training.config import TrainingError, as_numbers, load_train_config, nest
from sparus_gym.training.run import resume, train

__all__ = ["DISTRIBUTIONS", "SweepConfig", "TuneError", "load_sweep", "run_sweep"]

#: Distribution name → what its value must be.
DISTRIBUTIONS = {
    "choice": "a non-empty list of values",
    "grid": "a non-empty list of values (every one is run)",
    "uniform": "[low, high] with low < high",
    "loguniform": "[low, high] with 0 < low < high",
    "randint": "[low, high] integers with low < high (high excluded)",
}
_SCHEDULERS = ("none", "asha")
_SEARCHERS = ("random", "optuna")


class TuneError(ValueError):
    """A search-space file that cannot be used, with the file and the reason."""


@dataclass(frozen=True)
class SweepConfig:
    """One sweep; see ``configs/tune/*.yaml``."""

    train: str  # base training config: shipped name (configs/ppo/) or YAML path
    space: dict[str, dict[str, Any]]  # dotted training-config key → {distribution: argument}
    overrides: dict[str, Any] = field(default_factory=dict)  # dotted key → value, for every trial
    seeds: tuple[int, ...] = (0,)  # every sample is run once per seed
    num_samples: int = 1  # samples of the space (times every grid point)
    metric: str = "success_rate"  # a column of evaluations.csv: success_rate or <suite>_success_rate...
    mode: str = "max"
    scheduler: str = "none"  # none, or asha: stop the worst trials early at their validations
    grace_period: int = 100_000  # asha: env steps before a trial may be stopped
    reduction_factor: int = 2  # asha: the share 1/reduction_factor of trials goes on at each rung
    searcher: str = "random"  # random, or optuna (TPE; no grid, one seed)
    cpus_per_trial: float = 1.0
    max_concurrent: int | None = None  # trials at once (None: as many as the CPUs allow)


def _shipped(spec: str | Path) -> tuple[str, str]:
    path = Path(spec)
    if not path.suffix and not path.exists():
        found = shipped_file("tune", str(spec))
        if found is None:
            raise TuneError(f"no search-space file {spec!r} and no shipped one of that name ({shipped_names('tune')})")
        return found.read_text(), f"configs/tune/{spec}.yaml"
    try:
        return path.read_text(), str(path)
    except OSError as exc:
        raise TuneError(f"{path}: cannot read the search-space file ({exc.strerror})") from exc


def load_sweep(spec: str | Path) -> tuple[SweepConfig, str]:
    """The sweep in file (or shipped name) ``spec`` and where it came from, checked whole: unknown
    keys, impossible distributions and training-config keys that do not exist fail here, naming them."""
    text, source = _shipped(spec)
    data = yaml_mapping(text, source, TuneError)
    fields = [f.name for f in dataclasses.fields(SweepConfig)]
    check_keys(data, fields, where=source, required=("train", "space"), error=TuneError)
    data = as_numbers(data)
    try:
        sweep = _checked(data, source)
    except TrainingError as exc:
        raise TuneError(f"{source}: {exc}") from exc
    return sweep, source


def _checked(data: dict[str, Any], source: str) -> SweepConfig:
    for name in ("space", "overrides"):
        if not isinstance(data.get(name, {}), dict):
            raise TuneError(f"{source}: {name} must be a mapping of dotted training-config keys")
    if not data["space"]:
        raise TuneError(f"{source}: space is empty: name at least one parameter to search")
    for key, dist in data["space"].items():
        _check_distribution(key, dist, source)
    seeds = data.get("seeds", [0])
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) and s >= 0 for s in seeds):
        raise TuneError(f"{source}: seeds must be a non-empty list of non-negative integers, got {seeds!r}")
    data["seeds"] = tuple(seeds)
    for name, hint in typing.get_type_hints(SweepConfig).items():
        if name in data:
            data[name] = check_type(data[name], hint, f"{source}: {name}", TuneError)
    sweep = SweepConfig(**data)
    _check_settings(sweep, source)
    # Every trial's config must load: a key the training config lacks, or a value it refuses, fails now.
    try:
        cfg = _trial_config(sweep, {k: _example(d) for k, d in sweep.space.items()}, sweep.seeds[0])
    except TrainingError as exc:
        raise TuneError(f"{source}: train {sweep.train!r} with the overrides and a value of space: {exc}") from exc
    columns = ("success_rate", "collision_rate", "mean_reward",
               *(f"{Path(s).stem}_{r}" for s in cfg.eval.suites for r in ("success_rate", "collision_rate")))
    if sweep.metric not in columns:
        raise TuneError(f"{source}: metric {sweep.metric!r} is not a validation rate of the trials; one of "
                        f"{', '.join(columns)}")
    return sweep


def _check_settings(sweep: SweepConfig, source: str) -> None:
    for name, valid in (("scheduler", _SCHEDULERS), ("searcher", _SEARCHERS), ("mode", ("max", "min"))):
        if getattr(sweep, name) not in valid:
            raise TuneError(f"{source}: {name} must be one of {', '.join(valid)}, got {getattr(sweep, name)!r}")
    for name in ("num_samples", "grace_period", "reduction_factor"):
        value = getattr(sweep, name)
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise TuneError(f"{source}: {name} must be a positive integer, got {value!r}")
    if sweep.reduction_factor < 2:
        raise TuneError(f"{source}: reduction_factor must be 2 or more, got {sweep.reduction_factor}")
    if not isinstance(sweep.cpus_per_trial, int | float) or not 0 < sweep.cpus_per_trial < math.inf:
        raise TuneError(f"{source}: cpus_per_trial must be a positive number, got {sweep.cpus_per_trial!r}")
    if sweep.max_concurrent is not None and (not isinstance(sweep.max_concurrent, int) or sweep.max_concurrent < 1):
        raise TuneError(f"{source}: max_concurrent must be a positive integer or null, got {sweep.max_concurrent!r}")
    if sweep.searcher == "optuna":
        grids = [k for k, d in sweep.space.items() if "grid" in d]
        if grids or len(sweep.seeds) > 1:
            raise TuneError(f"{source}: the optuna searcher samples every value: no grid ({', '.join(grids)}) and one "
                            f"seed (got {len(sweep.seeds)}); use choice, or the random searcher")


def _check_distribution(key: str, dist: Any, source: str) -> None:
    where = f"{source}: space.{key}"
    if not isinstance(dist, dict) or len(dist) != 1:
        raise TuneError(f"{where} must be one distribution, e.g. {{loguniform: [1e-4, 1e-3]}}; one of "
                        f"{', '.join(DISTRIBUTIONS)}")
    (name, arg), = dist.items()
    if name not in DISTRIBUTIONS:
        raise TuneError(f"{where}: unknown distribution {name!r}; one of {', '.join(DISTRIBUTIONS)}")
    ok = isinstance(arg, list) and len(arg) > 0
    if name in ("uniform", "loguniform", "randint"):
        numbers = ok and len(arg) == 2 and all(isinstance(a, int | float) and not isinstance(a, bool)
                                               and math.isfinite(a) for a in arg)
        ok = numbers and arg[0] < arg[1] and (name != "loguniform" or arg[0] > 0) and (
            name != "randint" or all(isinstance(a, int) for a in arg))
    if not ok:
        raise TuneError(f"{where}: {name} takes {DISTRIBUTIONS[name]}, got {arg!r}")


def _example(dist: dict[str, Any]) -> Any:
    """A value the distribution can draw (to check the trial config before the sweep starts)."""
    (arg,) = dist.values()
    return arg[0]


def _trial_config(sweep: SweepConfig, params: dict[str, Any], seed: int) -> Any:
    settings = nest({**sweep.overrides, **params, "seed": seed}, "the sweep")
    return load_train_config(sweep.train, settings)


def _param_space(sweep: SweepConfig) -> dict[str, Any]:
    from ray import tune

    space: dict[str, Any] = {}
    draws = {"choice": tune.choice, "grid": tune.grid_search, "uniform": lambda a: tune.uniform(*a),
             "loguniform": lambda a: tune.loguniform(*a), "randint": lambda a: tune.randint(*a)}
    for key, dist in sweep.space.items():
        (name, arg), = dist.items()
        space[key] = draws[name](arg)
    space["seed"] = tune.grid_search(list(sweep.seeds)) if len(sweep.seeds) > 1 else sweep.seeds[0]
    return space


def _trial(params: dict[str, Any], sweep: SweepConfig, runs: str) -> None:
    """One trial on a Ray worker: the run folder of ``sparus-gym train``, each validation reported."""
    from ray import tune

    params = dict(params)
    seed = params.pop("seed")
    cfg = _trial_config(sweep, params, seed)
    run = Path(runs) / tune.get_context().get_trial_id()

    def report(row: dict[str, Any]) -> None:
        tune.report({k: float(v) for k, v in row.items() if isinstance(v, int | float)})

    # A trial Tune restarts (after a worker failure) goes on from its run folder's last checkpoint.
    code = resume(run, report=report) if (run / "config.yaml").is_file() else train(cfg, run, report=report)
    if code != 0:
        raise RuntimeError(f"trial {run.name} stopped with status {code}; its run folder: {run}")


def _trial_count(sweep: SweepConfig) -> int:
    """How many trials the sweep runs: its samples, times every grid point, times its seeds."""
    grid = math.prod(len(arg) for dist in sweep.space.values() for name, arg in dist.items() if name == "grid")
    return sweep.num_samples * grid * (len(sweep.seeds) if len(sweep.seeds) > 1 else 1)


def _progress_callback(label: str, total: int, clock: Callable[[], float] = time.monotonic,
                       write: Callable[[str], None] | None = None) -> Any:
    """A Tune callback printing ``label``'s finished trials, the time each takes, ETA, how many run and
    how many failed: on every trial's end, and at most every 30 s between (see :mod:`sparus_gym.ticker`)."""
    from ray.tune import Callback

    from sparus_gym.ticker import Ticker

    class ProgressLines(Callback):
        def __init__(self) -> None:
            self.ticker = Ticker(label, total, "trials", clock=clock, write=write)

        def _update(self, trials: list[Any], force: bool) -> None:
            status = [t.status for t in trials]
            failed = status.count("ERROR")
            note = f"{status.count('RUNNING')} running" + (f", {failed} failed" if failed else "")
            self.ticker.update(status.count("TERMINATED") + failed, note, force)

        def on_step_end(self, iteration: int, trials: list[Any], **info: Any) -> None:
            self._update(trials, force=False)

        def on_trial_complete(self, iteration: int, trials: list[Any], trial: Any, **info: Any) -> None:
            self._update(trials, force=True)

        def on_trial_error(self, iteration: int, trials: list[Any], trial: Any, **info: Any) -> None:
            self._update(trials, force=True)

    return ProgressLines()


def run_sweep(spec: str | Path, out: Path, address: str | None = None, name: str | None = None) -> Path:
    """Run the sweep in file ``spec`` into ``out/<name>`` (default: the file's stem); the sweep folder."""
    sweep, source = load_sweep(spec)
    from ray import tune

    from sparus_gym.evaluation.distributed import connect

    connect(address)
    folder = (out / (name or Path(source).stem)).resolve()
    runs = folder / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    scheduler = None
    if sweep.scheduler == "asha":
        from ray.tune.schedulers import ASHAScheduler

        scheduler = ASHAScheduler(time_attr="timesteps", grace_period=sweep.grace_period,
                                  reduction_factor=sweep.reduction_factor, max_t=10**12)
    searcher = None
    if sweep.searcher == "optuna":
        from ray.tune.search.optuna import OptunaSearch

        searcher = OptunaSearch(seed=sweep.seeds[0])
    # On a terminal Tune's own status table is enough; a log gets a line per finished trial and every 30 s.
    callbacks = [] if on_terminal() else [_progress_callback(f"tune {folder.name}", _trial_count(sweep))]
    trainable = tune.with_resources(tune.with_parameters(_trial, sweep=sweep, runs=str(runs)),
                                    {"cpu": sweep.cpus_per_trial})
    tuner = tune.Tuner(
        trainable,
        param_space=_param_space(sweep),
        tune_config=tune.TuneConfig(metric=sweep.metric, mode=sweep.mode, num_samples=sweep.num_samples,
                                    scheduler=scheduler, search_alg=searcher,
                                    max_concurrent_trials=sweep.max_concurrent,
                                    trial_dirname_creator=lambda trial: trial.trial_id),
        run_config=tune.RunConfig(name="tune", storage_path=str(folder), verbose=1, callbacks=callbacks),
    )
    grid = tuner.fit()
    rows = _write_results(grid, sweep, folder, runs)
    failed = [r for r in rows if r["error"]]
    if len(failed) == len(rows):  # Tune itself returns normally: no trial, no best config, yet no error
        lines = [line for line in failed[0]["error"].splitlines() if line.strip()] if failed else ["no trials"]
        raise TuneError(f"{source}: every trial failed ({len(failed)} of {len(rows)}), the first with: "
                        f"{lines[-1].strip()}; see {folder / 'results.csv'}")
    return folder


def _write_results(grid: Any, sweep: SweepConfig, folder: Path, runs: Path) -> list[dict[str, Any]]:
    """results.csv, best-config.yaml and validation.png of a finished sweep; the rows of results.csv."""
    from sparus_gym.evaluation.plots import plot_validation

    rows = []
    for result in grid:
        trial = Path(result.path).name  # the trial's id, as its run folder is named
        run = runs / trial
        history = result.metrics_dataframe
        best = None
        if history is not None and sweep.metric in history:
            best = float(history[sweep.metric].max() if sweep.mode == "max" else history[sweep.metric].min())
        metrics = result.metrics or {}
        rows.append({"trial": trial, "run": str(run), **{k: v for k, v in result.config.items()},
                     "timesteps": metrics.get("timesteps"), f"last_{sweep.metric}": metrics.get(sweep.metric),
                     f"best_{sweep.metric}": best, "error": str(result.error) if result.error else ""})
    sign = 1 if sweep.mode == "max" else -1
    rows.sort(key=lambda r: -sign * r[f"best_{sweep.metric}"] if r[f"best_{sweep.metric}"] is not None else math.inf)
    with open(folder / "results.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(dict.fromkeys(k for r in rows for k in r)))
        writer.writeheader()
        writer.writerows(rows)
    done = [r for r in rows if r[f"best_{sweep.metric}"] is not None]
    if done:
        shutil.copyfile(Path(done[0]["run"]) / "config.yaml", folder / "best-config.yaml")
    curves = {Path(r["run"]).name: Path(r["run"]) / "evaluations.csv" for r in rows
              if (Path(r["run"]) / "evaluations.csv").is_file()}
    if curves:
        plot_validation(curves, folder / "validation.png")
    return rows

