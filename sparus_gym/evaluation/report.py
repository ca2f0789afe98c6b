"""What ``sparus-gym evaluate`` runs and writes: every policy on every target, the summary table,
``results.json``, ``episodes.csv``, the resolved env config, the figures and the GIFs.

``results.json`` is written last and lists the files of its run, which is what a later ``--overwrite``
removes (and nothing else).
"""

from __future__ import annotations

import csv
import json
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["EVALUATE_FILES", "Request", "clear_out", "earlier_files", "policy_warnings", "print_table",
           "progress_display", "run", "short", "suite_version", "targets_of"]

#: The files evaluate writes into its --out folder, as it names them: what an earlier run left there
#: when its results.json lists none (a run that stopped before writing it).
EVALUATE_FILES = ("results.json", "episodes.csv", "env-config.yaml", "rates.png", "robustness.png", "episode-*.png",
                  "episode-*.gif", "compare-*.png", "compare-*.gif")


@dataclass(frozen=True)
class Request:
    """One ``evaluate``: what to run, on what, and where to write it (the CLI's options)."""

    policies: Sequence[str]
    suites: Sequence[str] = ()  # shipped suites, suite files or benchmarks (which stand for their suites)
    maps: Sequence[str] = ()
    episodes: int = 100
    seed: int = 0
    env_config: dict[str, Any] = field(default_factory=dict)
    workers: int = 1
    plot: int = 0  # figures of the first N episodes
    record: int = 0  # GIFs of the first N episodes
    compare: bool = False
    out: Path = Path("results")
    overwrite: bool = False
    vecnormalize: str | bool | None = None
    backend: str = "local"
    address: str | None = None
    command: Sequence[str] = ()  # recorded in results.json
    # The robustness evaluation (sparus_gym.evaluation.robustness): its factors ("all" for every one),
    # its levels (None: all), whether to go on from what --out holds, and the policy its CE is relative to.
    conditions: Sequence[str] | None = None
    levels: Sequence[int] | None = None
    resume: bool = False
    reference: str = "dwa"


def run(request: Request) -> Path:
    """Run ``request``, print its table and write its files; returns the ``results.json`` written.
    With ``conditions``, or the suite ``robustness``, it is the robustness evaluation
    (:func:`sparus_gym.evaluation.robustness.run`)."""
    from sparus_gym.evaluation.episodes import evaluate, summarize, summarize_benchmark
    from sparus_gym.evaluation.metrics import OUTCOMES
    from sparus_gym.evaluation.robustness import ROBUSTNESS
    from sparus_gym.evaluation.robustness import run as run_robustness

    r = request
    if r.conditions is not None or ROBUSTNESS in r.suites:
        return run_robustness(r)
    if r.levels is not None or r.resume:
        raise ValueError("--levels and --resume belong to the robustness evaluation: give --suite robustness or "
                         "--conditions")
    benchmarks, targets = targets_of(r.suites, r.maps)
    warnings = policy_warnings(r.policies, r.env_config)
    if r.compare and (len(r.policies) < 2 or not r.plot):
        raise ValueError("--compare draws the episodes --plot N traces of two or more --policy: give both")
    if r.record:
        from sparus_gym.envs.video import Recorder

        Recorder()  # fails here, with the install hint, rather than in a worker
    out = Path(r.out)
    clear_out(out, r.overwrite)  # before the episodes: GIFs are recorded into the folder as they run
    summaries: list[dict[str, Any]] = []
    episodes: list[Any] = []
    for policy in r.policies:
        for target in targets:
            results = evaluate(policy, target, r.episodes, r.seed, r.env_config, r.workers,
                               trace_episodes=set(range(r.plot)), record_episodes=set(range(r.record)),
                               record_dir=out, progress=progress_display(f"evaluate {policy} {short(target.name)}"),
                               vecnormalize=r.vecnormalize, backend=r.backend, address=r.address)
            summaries.append(summarize(results) | suite_version(target))
            episodes.extend(results)
    print_table(
        [_rounded(s) | {"suite": short(s["suite"])} for s in summaries],
        ["policy", "suite", "episodes", *(f"{o}_rate" for o in OUTCOMES), "spl", "mean_path_length",
         "mean_min_clearance", "decision_ms_median"],
    )
    overall = [
        summarize_benchmark(b.name, [s for s in summaries if s["policy"] == policy and s["suite"] in b.suites])
        for b in benchmarks if b for policy in r.policies
    ]
    if overall:
        print()
        print_table([_rounded(o) | {"suites": len(o["suites"])} for o in overall],
                    ["policy", "benchmark", "suites", "success_rate", "collision_rate", "spl"])
    return _write(r, out, summaries, episodes, overall, warnings)


def _write(r: Request, out: Path, summaries: list[dict[str, Any]], episodes: list[Any], overall: list[dict[str, Any]],
           warnings: list[str]) -> Path:
    import yaml

    from sparus_gym import __version__
    from sparus_gym.config import config_to_dict, make_config
    from sparus_gym.planning.move_base import stack_digest

    config = make_config(r.env_config)
    resolved = config_to_dict(config)
    rows = [e.row() for e in episodes]
    with open(out / "episodes.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / "env-config.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))
    figures = _figures(r, out, summaries, episodes, config.vehicle.hull_radius)
    videos = [Path(e.video) for e in episodes if e.video]
    files = sorted({p.name for p in [out / "episodes.csv", out / "env-config.yaml", *figures, *videos]
                    if p.parent.resolve() == out.resolve()})
    results = out / "results.json"
    # Last, with the list of what this run wrote: what a later --overwrite removes.
    results.write_text(json.dumps(
        {"command": list(r.command), "version": __version__, "dwa_stack": stack_digest(), "env_config": resolved,
         "warnings": warnings, "results": summaries, "benchmarks": overall, "files": files}, indent=2))
    print(f"wrote {results}, {out / 'episodes.csv'} and figures in {out}")
    return results


def targets_of(suites: Sequence[str], maps: Sequence[str]) -> tuple[list[Any], list[Any]]:
    """The benchmarks among ``suites`` (None for a plain suite), and every suite and map to evaluate on:
    a benchmark stands for its suites, each suite comes once."""
    from sparus_gym.evaluation.episodes import Target
    from sparus_gym.maps import load_benchmark

    benchmarks = [load_benchmark(spec) for spec in suites]
    names = [name for spec, b in zip(suites, benchmarks, strict=True) for name in (b.suites if b else [spec])]
    return benchmarks, [Target("suite", s) for s in dict.fromkeys(names)] + [Target("map", m) for m in maps]


def policy_warnings(policies: Sequence[str], env_config: dict[str, Any]) -> list[str]:
    """Warn (on stderr) of model pickles, and return the warnings of learned policies scored on another
    env config than their own, which results.json records."""
    from sparus_gym.agents import agent_names
    from sparus_gym.baselines import BASELINES
    from sparus_gym.evaluation.episodes import env_mismatch

    for spec in policies:
        if spec not in BASELINES and spec not in agent_names() and spec.endswith(".zip") and Path(spec).is_file():
            print(f"sparus-gym: warning: {spec} is a pickle: loading it runs code from whoever wrote it; "
                  "load only model files you trust (shipped agents are checked against their SHA-256)",
                  file=sys.stderr)
    # A model scored on another env than its own is a fair test of it, but it must be the user's choice.
    warnings = [w for w in (env_mismatch(spec, env_config) for spec in dict.fromkeys(policies)) if w]
    for w in warnings:
        print(f"sparus-gym: warning: {w}", file=sys.stderr)
    return warnings


def clear_out(out: Path, overwrite: bool, resumable: bool = False) -> None:
    """Make folder ``out`` for a new evaluate: an earlier one's files there are refused, or removed with
    ``overwrite`` (and nothing else is); ``resumable``: the refusal offers ``--resume`` too."""
    earlier = earlier_files(out)
    if earlier and not overwrite:
        shown = ", ".join(p.name for p in earlier[:4]) + (", ..." if len(earlier) > 4 else "")
        resume = "--resume to go on from its cells, " if resumable else ""
        raise ValueError(f"{out} holds the files of an earlier evaluate ({shown}): give {resume}--overwrite to "
                         "replace them, or another --out")
    for file in earlier:
        file.unlink()
    out.mkdir(parents=True, exist_ok=True)


def earlier_files(out: Path) -> list[Path]:
    """The files an earlier ``evaluate`` wrote in folder ``out``: those its results.json lists, or else
    those named as evaluate names them."""
    if not out.is_dir():
        return []
    try:
        listed = json.loads((out / "results.json").read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError):
        listed = None
    if isinstance(listed, list) and all(isinstance(n, str) for n in listed):
        # Plain names only: a results.json cannot point the removal outside the folder.
        files = [out / n for n in [*listed, "results.json"] if n == Path(n).name and n not in ("", "..")]
    else:
        files = [p for pattern in EVALUATE_FILES for p in out.glob(pattern)]
    return sorted({f for f in files if f.is_file()})


def _figures(r: Request, out: Path, summaries: list[dict[str, Any]], episodes: list[Any],
             hull_radius: float) -> list[Path]:
    """rates.png, the traced episodes' figures and, with ``compare``, the policies side by side: the
    files written."""
    from sparus_gym.envs.video import side_by_side
    from sparus_gym.evaluation.plots import plot_comparison, plot_episode, plot_rates

    written = [out / "rates.png"]
    plot_rates(summaries, written[0])
    for e in episodes:
        if e.trace is not None:
            written.append(out / f"{e.stem}.png")
            plot_episode(e, written[-1], hull_radius)
        if e.video:
            print(f"recorded {e.video}")
    if not r.compare:
        return written
    for name in dict.fromkeys(e.target for e in episodes):
        for i in range(r.plot):
            same = [e for e in episodes if e.target == name and e.episode == i and e.trace is not None]
            written.append(out / f"compare-{Path(name).stem}-{i}.png")
            plot_comparison(same, written[-1], hull_radius)
        for i in range(r.record):
            gifs = [Path(e.video) for e in episodes if e.target == name and e.episode == i and e.video]
            if len(gifs) > 1:
                written.append(Path(side_by_side(gifs, out / f"compare-{Path(name).stem}-{i}.gif")))
                print(f"recorded {written[-1]}")
    return written


def progress_display(label: str) -> Callable[[Iterator[Any], int], Iterator[Any]]:
    """How ``label``'s episodes show as they come in: a bar on a terminal, a line now and then in a log
    (which would get every redraw of the bar)."""
    from sparus_gym.ticker import Ticker, on_terminal

    def lines(results: Iterator[Any], total: int) -> Iterator[Any]:
        ticker = Ticker(label, total, "episodes")
        for done, result in enumerate(results, 1):
            ticker.update(done)
            yield result

    def bar(results: Iterator[Any], total: int) -> Iterator[Any]:
        try:
            from tqdm import tqdm
        except ImportError:  # tqdm comes with the train extra; without it, lines
            return lines(results, total)
        return iter(tqdm(results, total=total, unit="episode", desc=label, leave=False))

    return bar if on_terminal() else lines


def print_table(rows: list[dict[str, Any]], columns: Sequence[str]) -> None:
    """``rows`` as a plain-text table of ``columns``."""
    widths = [max(len(c), *(len(str(r[c])) for r in rows)) for c in columns]
    print("  ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True)))
    for r in rows:
        print("  ".join(str(r[c]).ljust(w) for c, w in zip(columns, widths, strict=True)))


def suite_version(target: Any) -> dict[str, int]:
    """The version of a suite target's maps, which its scores hold for (nothing for a map)."""
    from sparus_gym.maps import load_suite

    return {"suite_version": load_suite(target.name).version} if target.kind == "suite" else {}


def short(target: str) -> str:
    """A suite or map file as its figures name it (the file's stem); shipped names as they are."""
    return Path(target).stem if target.endswith((".yaml", ".yml")) else target


def _rounded(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: round(v, 3) if isinstance(v, float) else v for k, v in summary.items()}
