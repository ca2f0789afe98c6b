"""Scores over training seeds: per suite, the mean success and the interquartile mean (IQM) of SPL with
stratified-bootstrap 95 % intervals, and over the benchmark the IQM of the suites' success rates, the
estimators of rliable (Agarwal et al. 2021, "Deep reinforcement learning at the edge of the statistical
precipice"). ``pip install "sparus-gym[stats]"`` installs it.

The input is one ``sparus-gym evaluate`` results folder per training seed of one recipe
(:func:`load_run`), all on the same suites, episodes and env seeds, of one package version and env
config (:func:`check_runs` refuses anything else). A suite's scores are then rliable's (runs × tasks)
matrix with runs = the training seeds and tasks = the suite's episodes: episode i is the same map and
env seed for every training seed, so the episodes are the strata. :func:`aggregate` gives

- per suite, **success**: the mean of the seeds × episodes 0/1 outcomes (rliable's ``aggregate_mean``);
  its interval resamples the episodes and, within each drawn episode, the seeds (rliable's stratified
  bootstrap with ``task_bootstrap=True``), so it covers another draw of maps as well as of training
  seeds. With one seed there is nothing to resample within an episode: the interval is over the
  episodes only, and the output says so.
- per suite, **SPL**: the IQM (rliable's ``aggregate_iqm``, scipy's ``trim_mean(..., 0.25)``: the mean
  of what is left once ⌊n/4⌋ values are dropped at each end) of the seeds × episodes per-episode SPL,
  S ℓ / max(p, ℓ) (:func:`sparus_gym.evaluation.metrics.spl` of the one episode), with the same interval.
- over the benchmark, **success**: the IQM of the per-(seed, suite) success rates, runs × tasks = seeds ×
  suites, its interval the stratified bootstrap over the seeds within each suite (rliable's default,
  as its papers report aggregates). With one seed the runs are the episodes instead: they are
  resampled within each suite and the IQM taken of the suites' rates.

Success gets the mean and not the IQM because an IQM of 0/1 values is degenerate: the middle half of
the sorted outcomes is all ones as soon as more than 75 % of the episodes succeed (and all zeros below
25 %), so it would read 1.00 for a policy that fails one episode in five. The IQM is kept for scores that
vary continuously: SPL, and the success rates of whole (seed, suite) evaluations.

Every interval is the percentile interval of ``reps`` bootstrap resamples, each bootstrap started from
the same ``seed``, so a run is reproducible. A suite where every episode of every seed succeeded gets
[1, 1], as a bootstrap of ones draws only ones: there the Wilson interval ``evaluate`` reports is the one
to quote.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sparus_gym.evaluation.metrics import spl

__all__ = ["CONFIDENCE", "Run", "aggregate", "check_runs", "load_run", "markdown_table", "plot_intervals",
           "score_matrices", "stratified_interval"]

CONFIDENCE = 0.95
_INSTALL = 'the seed statistics need rliable: pip install "sparus-gym[stats]"'


@dataclass(frozen=True)
class Run:
    """One training seed's evaluation: what :func:`load_run` reads of an ``evaluate`` results folder."""

    source: Path  # its results.json
    policy: str
    version: str | None  # the sparus-gym that scored it (results before 0.13.0 record none)
    env_config: dict[str, Any]
    benchmarks: dict[str, tuple[str, ...]]  # benchmark name → its suites, as results.json lists them
    episodes: dict[str, list[dict[str, str]]]  # suite → its episodes.csv rows, in episode order


def load_run(path: Path | str, policy: str | None = None) -> Run:
    """The episodes of ``policy`` (the only policy there when None) in an evaluate results folder or its
    ``results.json``, with ``episodes.csv`` beside it."""
    path = Path(path)
    source = path / "results.json" if path.is_dir() else path
    if not source.is_file():
        raise ValueError(f"{path}: no results.json of `sparus-gym evaluate`")
    results = json.loads(source.read_text())
    table = source.with_name("episodes.csv")
    if not table.is_file():
        raise ValueError(f"{source}: no episodes.csv beside it, which holds the episodes the statistics need")
    with open(table, newline="") as f:
        rows = list(csv.DictReader(f))
    if rows and "factor" in rows[0]:
        raise ValueError(f"{table}: a robustness evaluation (episodes under condition cells); give plain "
                         "evaluations, one per training seed")
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    if policy is None:
        if len(policies) != 1:
            raise ValueError(f"{table} holds the episodes of {len(policies)} policies ({', '.join(policies)}): "
                             "give the one to aggregate (--policy)")
        policy = policies[0]
    elif policy not in policies:
        raise ValueError(f"{table} has no episodes of {policy!r}; it has {', '.join(policies) or 'none'}")
    episodes: dict[str, list[dict[str, str]]] = {}
    for r in rows:
        if r["policy"] == policy:
            episodes.setdefault(r["target"], []).append(r)
    for suite, mine in episodes.items():
        mine.sort(key=lambda r: int(r["episode"]))
        # A truncated episodes.csv would otherwise pass for a smaller evaluation.
        summary = [s for s in results["results"] if s["policy"] == policy and s["suite"] == suite]
        if summary and summary[0]["episodes"] != len(mine):
            raise ValueError(f"{table}: {len(mine)} episodes of {suite}, where results.json counts "
                             f"{summary[0]['episodes']}")
    benchmarks = {b["benchmark"]: tuple(b["suites"]) for b in results.get("benchmarks", [])
                  if b["policy"] == policy}
    return Run(source=source, policy=policy, version=results.get("version"),
               env_config=results.get("env_config", {}), benchmarks=benchmarks, episodes=episodes)


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out |= _flat(v, f"{prefix}{k}.")
        else:
            out[f"{prefix}{k}"] = v
    return out


def check_runs(runs: Sequence[Run]) -> None:
    """Refuse runs that are not the same evaluation of different seeds, with a message naming the
    first difference: package version, env config, suites, episodes per suite, env seeds per episode."""
    if not runs:
        raise ValueError("no results to aggregate")
    first = runs[0]
    for run in runs[1:]:
        pair = f"{first.source} and {run.source}"
        if run.version != first.version:
            raise ValueError(f"different package versions: {first.version} in {first.source}, {run.version} in "
                             f"{run.source}")
        a, b = _flat(first.env_config), _flat(run.env_config)
        changed = sorted(k for k in a.keys() | b.keys() if a.get(k) != b.get(k))
        if changed:
            raise ValueError(f"different env configs in {pair}: {', '.join(changed[:5])}"
                             + (f" and {len(changed) - 5} more" if len(changed) > 5 else ""))
        if set(run.episodes) != set(first.episodes):
            raise ValueError(f"different suites: {', '.join(first.episodes)} in {first.source}; "
                             f"{', '.join(run.episodes)} in {run.source}")
        for suite, mine in first.episodes.items():
            theirs = run.episodes[suite]
            if len(theirs) != len(mine):
                raise ValueError(f"different episode counts on {suite}: {len(mine)} in {first.source}, "
                                 f"{len(theirs)} in {run.source}")
            for x, y in zip(mine, theirs, strict=True):
                if (x["episode"], x["seed"], x["map_seed"]) != (y["episode"], y["seed"], y["map_seed"]):
                    raise ValueError(f"different episodes on {suite}: episode {x['episode']} has env seed "
                                     f"{x['seed']} and map seed {x['map_seed']} in {first.source}, episode "
                                     f"{y['episode']} env seed {y['seed']} and map seed {y['map_seed']} in "
                                     f"{run.source}")


def score_matrices(runs: Sequence[Run]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Suite → (success, SPL), each a (seeds × episodes) matrix of per-episode scores."""
    out = {}
    for suite in runs[0].episodes:
        success = [[r["outcome"] == "success" for r in run.episodes[suite]] for run in runs]
        scores = [[spl([s], [float(r["shortest_path"])], [float(r["path_length"])])
                   for s, r in zip(ok, run.episodes[suite], strict=True)]
                  for ok, run in zip(success, runs, strict=True)]
        out[suite] = (np.array(success, dtype=float), np.array(scores, dtype=float))
    return out


def _require_rliable() -> None:
    """Import rliable (and arch, which its library imports), or fail with the install hint."""
    try:
        import rliable.library
        import rliable.metrics  # noqa: F401
    # arch 7 with pandas 3 fails at import with a TypeError, the state a resolver left to itself reaches.
    except (ImportError, TypeError) as exc:
        raise ImportError(f"{_INSTALL} (importing it failed: {exc})") from exc


def stratified_interval(scores: np.ndarray, func: Callable[[np.ndarray], float], task_bootstrap: bool,
                        reps: int, seed: int) -> tuple[float, float]:
    """The 95 % percentile interval of ``func`` over rliable's stratified bootstrap of the (runs × tasks)
    matrix ``scores``: the runs resampled within each task, and with ``task_bootstrap`` the tasks too."""
    _require_rliable()
    from arch.bootstrap import IIDBootstrap
    from rliable.library import StratifiedBootstrap

    class Stratified(StratifiedBootstrap):
        # rliable 1.2.0 hands arch a `random_state` keyword, which arch 8 and later take for data (a
        # TypeError), and draws its indices from numpy's global generator: this sets arch up with a seed
        # and draws rliable's same indices from the bootstrap's own generator, under arch 7 and 8+ alike.
        def __init__(self) -> None:
            IIDBootstrap.__init__(self, scores, seed=seed)
            self._args_shape = scores.shape
            self._num_tasks = scores.shape[1]
            self._parameters = [self._num_tasks, task_bootstrap]
            self._task_bootstrap = task_bootstrap
            self._strata_indices = self._get_strata_indices()

        def update_indices(self) -> tuple[np.ndarray, ...]:
            runs = self.generator.integers(self._num_items, size=self._args_shape)
            if self._task_bootstrap:
                tasks = self.generator.integers(self._num_tasks, size=self._strata_indices[0].shape)
                return (runs, tasks, *self._strata_indices[1:])
            return (runs, *self._strata_indices)

    ci = Stratified().conf_int(lambda x: np.array([func(x)]), reps=reps, method="percentile", size=CONFIDENCE)
    return float(ci[0, 0]), float(ci[1, 0])


def _benchmark_name(runs: Sequence[Run]) -> str:
    suites = set(runs[0].episodes)
    return next((name for name, s in runs[0].benchmarks.items() if set(s) == suites), "all suites")


def aggregate(runs: Sequence[Run], label: str, reps: int = 10_000, seed: int = 0) -> dict[str, Any]:
    """The scores of ``label``'s runs, one per training seed (checked by :func:`check_runs`): per suite
    and over the benchmark, with their 95 % intervals and what they are over (see the module's text)."""
    check_runs(runs)
    _require_rliable()
    from rliable import metrics

    matrices = score_matrices(runs)
    n = len(runs)
    suites = []
    for suite, (success, scores) in matrices.items():
        suites.append({
            "suite": suite, "episodes": success.shape[1],
            "success_mean": float(metrics.aggregate_mean(success)),
            "success_ci95": list(stratified_interval(success, metrics.aggregate_mean, True, reps, seed)),
            "success_by_seed": [float(s) for s in success.mean(axis=1)],
            "spl_iqm": float(metrics.aggregate_iqm(scores)),
            "spl_iqm_ci95": list(stratified_interval(scores, metrics.aggregate_iqm, True, reps, seed)),
        })
    rates = np.array([s["success_by_seed"] for s in suites]).T  # seeds × suites
    if n > 1:
        overall = stratified_interval(rates, metrics.aggregate_iqm, False, reps, seed)
        over = "the seeds within each suite"
    else:
        counts = {m[0].shape[1] for m in matrices.values()}
        if len(counts) > 1:
            raise ValueError("the suites have different numbers of episodes: with one seed the benchmark's "
                             "interval resamples the episodes within each suite, which needs as many in each")
        outcomes = np.concatenate([m[0] for m in matrices.values()]).T  # episodes × suites

        def iqm_of_rates(x: np.ndarray) -> float:
            return float(metrics.aggregate_iqm(x.mean(axis=0)))

        overall = stratified_interval(outcomes, iqm_of_rates, False, reps, seed)
        over = "the episodes within each suite (one seed)"
    return {
        "label": label, "seeds": n, "sources": [str(r.source) for r in runs],
        "policies": list(dict.fromkeys(r.policy for r in runs)), "version": runs[0].version,
        "interval_over": "seeds and episodes" if n > 1 else "episodes only (one seed)",
        "reps": reps, "bootstrap_seed": seed,
        "suites": suites,
        "benchmark": {"name": _benchmark_name(runs), "suites": list(matrices),
                      "success_iqm": float(metrics.aggregate_iqm(rates)), "success_iqm_ci95": list(overall),
                      "interval_over": over},
    }


def _seeds(n: int) -> str:
    return f"{n} seed" + ("s" if n > 1 else "")


def _estimate(value: float, ci: Sequence[float]) -> str:
    return f"{value:.3f} [{ci[0]:.3f}, {ci[1]:.3f}]"


def markdown_table(groups: Sequence[dict[str, Any]]) -> str:
    """:func:`aggregate`'s results of one or more labels as a Markdown table: a row per (suite, label),
    then the benchmark's, then a line per label on what its intervals are over."""
    lines = ["| suite | label | seeds × episodes | success, mean [95 % CI] | SPL, IQM [95 % CI] | success by seed |",
             "|---|---|---:|---:|---:|---|"]
    for suite in dict.fromkeys(s["suite"] for g in groups for s in g["suites"]):
        for g in groups:
            for s in (s for s in g["suites"] if s["suite"] == suite):
                by_seed = ", ".join(f"{x:.2f}" for x in s["success_by_seed"])
                lines.append(f"| {suite} | {g['label']} | {g['seeds']} × {s['episodes']} | "
                             f"{_estimate(s['success_mean'], s['success_ci95'])} | "
                             f"{_estimate(s['spl_iqm'], s['spl_iqm_ci95'])} | {by_seed} |")
    for g in groups:
        b = g["benchmark"]
        lines.append(f"| {b['name']}: IQM of the suites' success | {g['label']} | {g['seeds']} × {len(b['suites'])} "
                     f"suites | {_estimate(b['success_iqm'], b['success_iqm_ci95'])} | | |")
    lines.append("")
    for g in groups:
        version = g["version"] or "(version not recorded)"
        lines.append(f"- {g['label']}: {_seeds(g['seeds'])}, sparus-gym {version}; suites' intervals over "
                     f"{g['interval_over']}, the benchmark's over {g['benchmark']['interval_over']}; 95 % "
                     f"percentile intervals of {g['reps']} stratified-bootstrap resamples, seed {g['bootstrap_seed']}.")
    return "\n".join(lines)


def plot_intervals(groups: Sequence[dict[str, Any]], path: Path | str) -> Path:
    """The intervals of :func:`aggregate`'s results as a figure: success and SPL side by side, a row per
    suite (and the benchmark's IQM under the suites' success), a colour per label."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    suites = list(dict.fromkeys(s["suite"] for g in groups for s in g["suites"]))
    rows = [*suites, "benchmark"]
    fig, axes = plt.subplots(1, 2, figsize=(9, 0.5 + 0.45 * len(rows) * max(1, len(groups) / 2)), sharey=True)
    height = 0.8 / len(groups)
    for i, g in enumerate(groups):
        colour = plt.get_cmap("tab10")(i % 10)
        mine = {s["suite"]: s for s in g["suites"]}
        for ax, key in ((axes[0], "success_mean"), (axes[1], "spl_iqm")):
            cis = "success_ci95" if key == "success_mean" else "spl_iqm_ci95"
            for row, suite in enumerate(suites):
                if suite in mine:
                    _interval(ax, row + (i - (len(groups) - 1) / 2) * height, mine[suite][key], mine[suite][cis],
                              height, colour)
        b = g["benchmark"]
        _interval(axes[0], len(suites) + (i - (len(groups) - 1) / 2) * height, b["success_iqm"],
                  b["success_iqm_ci95"], height, colour, label=f"{g['label']} ({_seeds(g['seeds'])})")
    axes[0].set_yticks(range(len(rows)), [*suites, "benchmark\n(IQM of suites)"])
    axes[0].invert_yaxis()
    axes[0].set_xlabel("success rate (mean; benchmark: IQM)")
    axes[1].set_xlabel("SPL (IQM)")
    for ax in axes:
        ax.set_xlim(-0.02, 1.02)
        ax.grid(axis="x", alpha=0.3)
    axes[0].legend(loc="upper left", fontsize="small")
    fig.suptitle("95 % stratified-bootstrap intervals", fontsize="medium")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def _interval(ax: Any, y: float, value: float, ci: Sequence[float], height: float, colour: Any,
              label: str | None = None) -> None:
    ax.barh(y, ci[1] - ci[0], left=ci[0], height=height * 0.8, color=colour, alpha=0.45, label=label)
    # In the label's colour, so that an interval of zero width still says whose it is.
    ax.plot([value, value], [y - height * 0.4, y + height * 0.4], color=colour, linewidth=2.5)
