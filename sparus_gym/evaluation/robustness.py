"""The robustness evaluation, ``sparus-gym evaluate --suite robustness`` (or ``--conditions``): every policy
on every target under the condition presets of :mod:`sparus_gym.conditions`, factor by factor and level
by level, with the same episodes (seeds and maps) in every cell.

A *cell* is one condition: a factor at a severity level 1–5, whose preset goes on top of the user's env
config, or level 0, the env as configured (today's evaluation), which every factor's curve starts from.
Per policy it reports the curves of success and collision rate against the level (the mean over the
targets, each counted once), and the corruption errors of ImageNet-C (Hendrycks & Dietterich 2019)
against the reference policy, the DWA: with E the failure rate (1 − success),
``CE_f = Σ_l E_policy(f, l) / Σ_l E_DWA(f, l)`` over the levels l ≥ 1 run, ``mCE`` their mean over the
factors, and the relative CE and mCE of ``E(f, l) − E(0)`` (see :func:`corruption_errors`).

Results are saved whenever a (policy, target, cell) completes, so ``--resume`` goes on where a run
stopped, or adds policies and cells to a folder (the DWA's cells are then not rerun for a new policy).
"""

from __future__ import annotations

import csv
import json
import math
import os
import statistics
import sys
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sparus_gym import conditions

if TYPE_CHECKING:
    from sparus_gym.evaluation.report import Request

__all__ = ["BASE", "FIGURE", "ROBUSTNESS", "Cell", "corruption_errors", "curves", "grid", "number", "ratio",
           "robustness_targets", "run", "scores"]

#: The suite name that stands for the robustness evaluation of the benchmark's suites.
ROBUSTNESS = "robustness"
#: The factor of the level-0 cell, which belongs to no factor and to every factor's curve.
BASE = "none"
#: The figure of the curves, beside results.json.
FIGURE = "robustness.png"

# Failure rates are means of k/n: sums that should be 0 come out as 1e-17, which must not become a huge ratio.
_EPS = 1e-9


@dataclass(frozen=True)
class Cell:
    """One condition of the grid: a factor at a level and its env config overlay (``{}`` at level 0)."""

    factor: str
    level: int
    conditions: dict[str, Any] = field(default_factory=dict, hash=False, compare=False)

    @property
    def name(self) -> str:
        """How tables and messages name it: ``current-3``, or ``level 0``."""
        return "level 0" if self.level == 0 else f"{self.factor}-{self.level}"


def grid(factors: Sequence[str], levels: Sequence[int] | None = None) -> list[Cell]:
    """The cells of ``factors`` (``all``: every factor) at ``levels`` (None: every level): level 0 once,
    then each factor's levels in order.

    Raises:
        ValueError: An unknown factor or level, naming the valid ones.
    """
    chosen = list(conditions.FACTORS) if "all" in factors else list(dict.fromkeys(factors))
    unknown = [f for f in chosen if f not in conditions.FACTORS]
    if unknown or not chosen:
        raise ValueError(f"unknown condition factor {', '.join(map(repr, unknown)) or '(none given)'}: the factors "
                         f"are {', '.join(conditions.FACTORS)}, or all")
    wanted = list(conditions.LEVELS) if levels is None else sorted(set(levels))
    bad = [level for level in wanted if level not in conditions.LEVELS]
    if bad or not wanted:
        raise ValueError(f"unknown severity level {', '.join(map(str, bad)) or '(none given)'}: the levels are "
                         f"{', '.join(map(str, conditions.LEVELS))}")
    cells = [Cell(BASE, 0)] if 0 in wanted else []
    return cells + [Cell(f, level, conditions.preset(f, level)) for f in chosen for level in wanted if level > 0]


def ratio(a: float, b: float) -> float:
    """``a / b`` where ``b`` > 0; inf where ``b`` is 0 and ``a`` is not (the reference never failed and
    the policy did); nan, undefined, where both are 0 or ``b`` < 0 (the reference did better under the
    conditions than without: a relative CE has no meaning then)."""
    a, b = (0.0 if abs(x) < _EPS else x for x in (a, b))
    if b > 0:
        return a / b
    return math.inf if b == 0 and a > 0 else math.nan


def corruption_errors(errors: dict[tuple[str, int], float], reference: dict[tuple[str, int], float],
                      factors: Sequence[str]) -> dict[str, Any]:
    """ImageNet-C's corruption errors of one policy from failure rates by (factor, level), its own
    ``errors`` and the ``reference`` policy's; level 0 is the key (:data:`BASE`, 0).

    For each factor f, over its levels l ≥ 1 that both hold: ``CE_f = Σ E(f, l) / Σ E_ref(f, l)`` and
    ``relative CE_f = Σ (E(f, l) − E(0)) / Σ (E_ref(f, l) − E_ref(0))`` (undefined without level 0); mCE
    and relative mCE are their means over ``factors``. Each ratio is :func:`ratio`'s, so inf and nan
    (undefined) carry into the means. Returns ``ce``, ``relative_ce`` (factor → value), ``mce``,
    ``relative_mce`` and ``levels`` (factor → the levels summed).
    """
    ce: dict[str, float] = {}
    relative: dict[str, float] = {}
    levels: dict[str, list[int]] = {}
    base = (BASE, 0)
    for f in factors:
        levels[f] = sorted(level for g, level in errors if g == f and level > 0 and (g, level) in reference)
        mine, theirs = [errors[f, level] for level in levels[f]], [reference[f, level] for level in levels[f]]
        ce[f] = ratio(sum(mine), sum(theirs)) if levels[f] else math.nan
        if levels[f] and base in errors and base in reference:
            relative[f] = ratio(sum(e - errors[base] for e in mine), sum(e - reference[base] for e in theirs))
        else:
            relative[f] = math.nan
    return {"ce": ce, "relative_ce": relative, "mce": _mean(ce.values()),
            "relative_mce": _mean(relative.values()), "levels": levels}


def _mean(values: Iterable[float]) -> float:
    values = list(values)
    return statistics.fmean(values) if values else math.nan


def curves(summaries: Sequence[dict[str, Any]], targets: Sequence[str]) -> list[dict[str, Any]]:
    """Per (policy, factor, level), the mean over ``targets`` of the summaries' success, collision and
    failure rates; a cell some target of which a policy lacks (a run stopped there) has no point."""
    rows: dict[tuple[str, str, int], dict[str, dict[str, Any]]] = {}
    for s in summaries:
        rows.setdefault((s["policy"], s["factor"], s["level"]), {})[s["suite"]] = s
    out = []
    for (policy, factor, level), by_target in rows.items():
        if set(by_target) != set(targets):
            continue
        success = statistics.fmean(by_target[t]["success_rate"] for t in targets)
        out.append({"policy": policy, "factor": factor, "level": level, "targets": len(targets),
                    "success_rate": success, "failure_rate": 1.0 - success,
                    "collision_rate": statistics.fmean(by_target[t]["collision_rate"] for t in targets)})
    return out


def scores(points: Sequence[dict[str, Any]], factors: Sequence[str], reference: str) -> list[dict[str, Any]]:
    """Every policy's :func:`corruption_errors` from the curves' ``points``, against ``reference``."""
    errors: dict[str, dict[tuple[str, int], float]] = {}
    for p in points:
        errors.setdefault(p["policy"], {})[p["factor"], p["level"]] = p["failure_rate"]
    theirs = errors.get(reference, {})
    return [{"policy": policy, "reference": reference, **corruption_errors(mine, theirs, factors)}
            for policy, mine in errors.items()]


def number(x: float) -> float | str:
    """A ratio as results.json holds it: a number, or ``inf``, or ``undefined`` (JSON has neither)."""
    return x if math.isfinite(x) else "inf" if x > 0 else "undefined"


def _shown(x: float | None) -> str:
    if x is None:
        return "-"
    return f"{x:.2f}" if math.isfinite(x) else "inf" if x > 0 else "undefined"


# --- running it ---------------------------------------------------------------------------------------------


def _keyed(job: tuple[tuple[str, str, str, int], Any, Any]) -> tuple[tuple[str, str, str, int], Any]:
    """A worker's job tagged with its (policy, target, factor, level), which its results do not say."""
    key, fn, args = job
    return key, fn(args)


def run(r: Request) -> Path:
    """Run the robustness evaluation of ``r`` (a :class:`~sparus_gym.evaluation.report.Request` with
    ``conditions``, or the suite :data:`ROBUSTNESS`, which stands for the benchmark's suites); print its
    tables, write its files, and return the ``results.json`` written."""
    from sparus_gym import __version__
    from sparus_gym.checks import merged
    from sparus_gym.config import MAP_KEYS, config_to_dict, make_config
    from sparus_gym.envs import warm_up
    from sparus_gym.evaluation.episodes import Job, check_backend, episode_jobs, make_policy, run_jobs
    from sparus_gym.evaluation.report import clear_out, earlier_files, policy_warnings

    cells = grid(r.conditions or ["all"], r.levels)
    if r.plot or r.record or r.compare:
        raise ValueError("--plot, --record and --compare draw single episodes, not a grid of cells: evaluate one "
                         "condition for them, with its preset as --env-config (current-3, or "
                         "configs/conditions/current-3.yaml)")
    if r.resume and r.overwrite:
        raise ValueError("--resume keeps what --out holds and --overwrite removes it: give one")
    check_backend(r.backend, r.workers, r.address)
    targets = robustness_targets(r.suites, r.maps)
    policies = list(dict.fromkeys(r.policies))
    if r.reference not in policies:
        policies.append(r.reference)
        print(f"{r.reference} runs too: it is the reference of the corruption errors (CE)")
    warnings = policy_warnings(policies, r.env_config)  # against the env as configured, as a plain evaluate
    configs = {}
    for cell in cells:
        configs[cell.factor, cell.level] = merged(r.env_config, cell.conditions, MAP_KEYS)
        try:
            make_config(configs[cell.factor, cell.level])
        except ValueError as exc:
            raise ValueError(f"the env config of {cell.name} (--env-config with its preset on top): {exc}") from None
    out = Path(r.out)
    state: dict[str, Any] = {
        "command": list(r.command), "version": __version__, "env_config": config_to_dict(make_config(r.env_config)),
        "episodes": r.episodes, "seed": r.seed, "reference": r.reference, "targets": [t.name for t in targets]}
    if r.resume and earlier_files(out):
        summaries, rows, known, warned = _resumed(out, state)
    else:
        if r.resume:
            print(f"nothing to resume in {out}: starting the grid")
        clear_out(out, r.overwrite, resumable=True)
        summaries, rows, known, warned = [], [], [], []
    cells = _union(known, cells)
    done = {(s["policy"], s["suite"], s["factor"], s["level"]) for s in summaries}
    # Cell by cell, level 0 first: a run stopped early has whole low levels rather than scattered cells.
    pending = [(p, t, c) for c in cells if (c.factor, c.level) in configs for p in policies for t in targets
               if (p, t.name, c.factor, c.level) not in done]
    jobs: list[Job] = [
        (_keyed, ((p, t.name, c.factor, c.level), fn, args)) for p, t, c in pending
        for fn, args in episode_jobs(p, t, r.episodes, r.seed, configs[c.factor, c.level], vecnormalize=r.vecnormalize)
    ]
    (out / "env-config.yaml").write_text(_yaml(state["env_config"]))
    doc = state | {"warnings": list(dict.fromkeys([*warned, *warnings])),
                   "policies": list(dict.fromkeys([*(s["policy"] for s in summaries), *policies]))}
    _save(out, doc, cells, summaries, rows, complete=False)  # from now on --resume and --overwrite know the folder

    def warm() -> None:
        for p in dict.fromkeys(p for p, _, _ in pending):
            modes = make_policy(p, r.vecnormalize)[1]
            for key in dict.fromkeys((c.factor, c.level) for q, _, c in pending if q == p):
                warm_up(config=configs[key], **modes, **targets[0].env_kwargs())

    total = len(cells) * len(doc["policies"]) * len(targets)
    print(f"robustness: {len(pending)} of {total} (policy, target, cell) to run, {len(pending) * r.episodes} episodes")
    stream = _episodes(run_jobs(jobs, r.backend, r.workers, r.address, warm) if jobs else iter(()), r, len(pending))
    by_key: dict[tuple[str, str, str, int], list[Any]] = {}
    try:
        for key, result in stream:
            by_key.setdefault(key, []).append(result)
            if len(by_key[key]) == r.episodes:
                summary, new_rows = _finished(key, by_key.pop(key), targets)
                summaries.append(summary)
                rows.extend(new_rows)
                _save(out, doc, cells, summaries, rows, complete=False)
    except (KeyboardInterrupt, Exception):
        print(f"sparus-gym: {out} holds the {len(summaries)} (policy, target, cell) done; --resume goes on from them",
              file=sys.stderr)
        raise
    return _report(out, doc, cells, summaries, rows)


def robustness_targets(suites: Sequence[str], maps: Sequence[str]) -> list[Any]:
    """The suites and maps of a robustness evaluation, as evaluate's (:data:`ROBUSTNESS` stands for the
    benchmark's suites)."""
    from sparus_gym.evaluation.report import targets_of

    return targets_of(["benchmark" if s == ROBUSTNESS else s for s in suites], maps)[1]


def _episodes(results: Iterator[Any], r: Request, count: int) -> Iterator[tuple[Any, Any]]:
    """(key, episode result) pairs of the jobs' results (a learned policy's come in batches), shown as
    they come in."""
    from sparus_gym.evaluation.report import progress_display

    def flat() -> Iterator[tuple[Any, Any]]:
        for key, item in results:
            yield from ((key, e) for e in (item if isinstance(item, list) else [item]))

    return progress_display("robustness")(flat(), count * r.episodes)


def _finished(key: tuple[str, str, str, int], results: list[Any], targets: Sequence[Any]
              ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The summary row and the episodes.csv rows of a completed (policy, target, factor, level)."""
    from sparus_gym.evaluation.episodes import summarize
    from sparus_gym.evaluation.report import suite_version

    _, target, factor, level = key
    results.sort(key=lambda e: e.episode)
    where = {"factor": factor, "level": level}
    summary = summarize(results) | where | suite_version(next(t for t in targets if t.name == target))
    rows = []
    for e in results:
        row = e.row()
        rows.append({k: row[k] for k in ("policy", "target")} | where | row)
    return summary, rows


def _union(known: Sequence[Cell], asked: Sequence[Cell]) -> list[Cell]:
    """The cells of the folder and of this run, level 0 first, then factor by factor."""
    cells = {(c.factor, c.level): c for c in [*known, *asked]}
    order = [BASE, *conditions.FACTORS]
    return sorted(cells.values(), key=lambda c: (order.index(c.factor), c.level))


def _resumed(out: Path, state: dict[str, Any]
             ) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[Cell], list[str]]:
    """The summaries, episode rows, cells and warnings of the robustness evaluation in ``out``, if it was run as
    ``state`` says this one is (the same episodes, seed, targets, env config, reference and version)
    and its cells' presets are still the same."""
    try:
        earlier = json.loads((out / "results.json").read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"--resume: cannot read {out / 'results.json'} ({exc})") from None
    if "robustness" not in earlier:
        raise ValueError(f"--resume: {out} holds a plain evaluate, not a robustness evaluation: give --overwrite "
                         "to replace it, or another --out")
    there = earlier["robustness"]
    compared = {k: v for k, v in state.items() if k not in ("command", "version", "env_config")}
    differ = [f"{k} {there.get(k)!r} there, {v!r} here" for k, v in compared.items() if there.get(k) != v]
    differ += [f"{k} {earlier.get(k)!r} there, {state[k]!r} here" for k in ("version",) if earlier.get(k) != state[k]]
    if earlier.get("env_config") != _plain(state["env_config"]):
        differ.append("the env config (see its env-config.yaml)")
    if differ:
        raise ValueError(f"--resume: {out} was run otherwise ({'; '.join(differ)}): run it so, or give --overwrite "
                         "or another --out")
    known = []
    for c in there["cells"]:
        now = {} if c["level"] == 0 else _plain(conditions.preset(c["factor"], c["level"]))
        if now != c["conditions"]:
            raise ValueError(f"--resume: the preset of {c['factor']}-{c['level']} changed since {out} ran it: give "
                             "--overwrite to rerun every cell")
        known.append(Cell(c["factor"], c["level"], c["conditions"]))
    summaries = earlier["results"]
    done = {(s["policy"], s["suite"], s["factor"], str(s["level"])) for s in summaries}
    rows = []
    if summaries:  # a run stopped before its first cell wrote no episodes.csv
        with open(out / "episodes.csv", newline="") as f:
            # A stop between writing episodes.csv and results.json leaves rows of cells results.json lacks.
            rows = [row for row in csv.DictReader(f)
                    if (row["policy"], row["target"], row["factor"], row["level"]) in done]
    print(f"resuming {out}: {len(summaries)} (policy, target, cell) done")
    return summaries, rows, known, list(earlier.get("warnings", []))


def _plain(data: Any) -> Any:
    """``data`` as JSON gives it back (tuples as lists), for comparing with what results.json holds."""
    return json.loads(json.dumps(data))


def _yaml(data: dict[str, Any]) -> str:
    import yaml

    return yaml.safe_dump(data, sort_keys=False)


def _save(out: Path, doc: dict[str, Any], cells: Sequence[Cell], summaries: Sequence[dict[str, Any]],
          rows: Sequence[dict[str, Any]], complete: bool, extra: dict[str, Any] | None = None,
          figure: bool = False) -> Path:
    """Write episodes.csv, then results.json, each whole or not at all (a stop in between leaves rows
    that results.json does not list, which :func:`_resumed` drops), in the grid's order: cells, then
    policies, targets and episodes, however the workers' results came in."""
    summaries, rows = _ordered(doc, cells, summaries, rows)
    if rows:
        _replace(out / "episodes.csv", lambda f: _csv(f, rows))
    files = sorted(["env-config.yaml", *(["episodes.csv"] if rows else []), *([FIGURE] if figure else [])])
    section = {k: doc[k] for k in ("episodes", "seed", "reference", "policies", "targets")} | {
        "factors": list(dict.fromkeys(c.factor for c in cells if c.level > 0)),
        "levels": sorted({c.level for c in cells}),
        "cells": [{"factor": c.factor, "level": c.level, "conditions": _plain(c.conditions),
                   "env_config": _resolved(doc["env_config"], c.conditions)} for c in cells],
    } | (extra or {})
    results = out / "results.json"
    _replace(results, lambda f: json.dump(
        {k: doc[k] for k in ("command", "version", "env_config", "warnings")}
        | {"complete": complete, "robustness": section, "results": list(summaries), "files": files}, f, indent=2))
    return results


def _ordered(doc: dict[str, Any], cells: Sequence[Cell], summaries: Sequence[dict[str, Any]],
             rows: Sequence[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """``summaries`` and ``rows`` by cell, policy, target and episode (rows read back from episodes.csv
    hold their numbers as text)."""
    cell = {(c.factor, c.level): k for k, c in enumerate(cells)}
    policy = {p: k for k, p in enumerate(doc["policies"])}
    target = {t: k for k, t in enumerate(doc["targets"])}
    return (sorted(summaries, key=lambda s: (cell[s["factor"], int(s["level"])], policy[s["policy"]],
                                             target[s["suite"]])),
            sorted(rows, key=lambda r: (cell[r["factor"], int(r["level"])], policy[r["policy"]], target[r["target"]],
                                        int(r["episode"]))))


def _resolved(env_config: dict[str, Any], overlay: dict[str, Any]) -> dict[str, Any]:
    """The whole env config of a cell: the resolved base with the cell's overlay."""
    from sparus_gym.checks import merged
    from sparus_gym.config import MAP_KEYS, config_to_dict, make_config

    return _plain(config_to_dict(make_config(merged(env_config, overlay, MAP_KEYS))))


def _csv(f: Any, rows: Sequence[dict[str, Any]]) -> None:
    writer = csv.DictWriter(f, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)


def _replace(path: Path, write: Any) -> None:
    """Write ``path`` through a temporary file beside it: a stop halfway leaves the old file whole."""
    part = path.with_name(path.name + ".part")
    with open(part, "w", newline="") as f:
        write(f)
    os.replace(part, path)


def _report(out: Path, doc: dict[str, Any], cells: Sequence[Cell], summaries: Sequence[dict[str, Any]],
            rows: Sequence[dict[str, Any]]) -> Path:
    """The curves, the scores, their tables and figure, and the complete results.json."""
    from sparus_gym.evaluation.plots import plot_robustness
    from sparus_gym.evaluation.report import print_table

    factors = list(dict.fromkeys(c.factor for c in cells if c.level > 0))
    summaries, rows = _ordered(doc, cells, summaries, rows)
    points = curves(summaries, doc["targets"])
    table = scores(points, factors, doc["reference"])
    levels = sorted({c.level for c in cells})
    at = {(p["policy"], p["factor"], p["level"]): p for p in points}
    lines = []
    for policy in doc["policies"]:
        for factor in factors or [BASE]:
            line: dict[str, Any] = {"policy": policy, "factor": factor}
            for level in levels:
                p = at.get((policy, BASE if level == 0 else factor, level))
                line[str(level)] = f"{p['success_rate']:.2f} / {p['collision_rate']:.2f}" if p else "-"
            lines.append(line)
    n = len(doc["targets"])
    print(f"success / collision rate by severity level (mean over {n} target{'s' if n > 1 else ''}, "
          f"{doc['episodes']} episode{'s' if doc['episodes'] > 1 else ''} each)")
    print_table(lines, ["policy", "factor", *map(str, levels)])
    print()
    print(f"corruption errors against {doc['reference']} (1.00 = the same failures; inf: it failed where "
          f"{doc['reference']} never did; undefined: 0 / 0, or no such levels run)")
    print_table([{"policy": s["policy"], **{f"CE {f}": _shown(s["ce"][f]) for f in factors},
                  "mCE": _shown(s["mce"]), "relative mCE": _shown(s["relative_mce"])} for s in table],
                ["policy", *(f"CE {f}" for f in factors), "mCE", "relative mCE"])
    plot_robustness(points, factors, out / FIGURE, {s["policy"]: s["mce"] for s in table})
    stored = [s | {k: {f: number(v) for f, v in s[k].items()} for k in ("ce", "relative_ce")}
              | {k: number(s[k]) for k in ("mce", "relative_mce")} for s in table]
    results = _save(out, doc, cells, summaries, rows, complete=True, extra={"curves": points, "scores": stored},
                    figure=True)
    print(f"wrote {results}, {out / 'episodes.csv'} and {out / FIGURE}")
    return results
