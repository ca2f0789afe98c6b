"""Markdown tables of `sparus-gym evaluate` results, for the README, the documentation and the model cards.

    python scripts/results_table.py results/baselines-100 [more result folders...]   # one table, printed
    python scripts/results_table.py --table headline       # a named table of the docs, printed
    python scripts/results_table.py --write                # rewrite every named table in README.md and docs/
    python scripts/results_table.py --check                # exit 1 if a table there differs from its results

The named tables (``TABLES``) are built from committed results only: the ``results.json`` of
`sparus-gym evaluate` folders under ``docs/results/``, the ``seed-scores.json`` of
``scripts/seed_scores.py`` there and the shipped agents' scores in ``agents/manifest.json``. In a
Markdown file a table sits between ``<!-- table: NAME -->`` and ``<!-- end table -->``; `--write`
replaces what is between them, and ``tests/test_docs_tables.py`` fails when a file's table and its
results disagree. Each table ends with the commands, package
versions and machines its rows come from.
"""

from __future__ import annotations

import argparse
import json
import re
import shlex
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "docs" / "results"
MANIFEST = ROOT / "agents" / "manifest.json"
#: The Markdown files whose marked tables `--write` and `--check` handle (docs/_build is left out).
DOC_GLOBS = ("README.md", "docs/*.md", "docs/**/*.md")

COLUMNS = [("success_rate", "success"), ("collision_rate", "collision"), ("out_of_bounds_rate", "out of bounds"),
           ("timeout_rate", "timeout"), ("aborted_rate", "aborted"), ("spl", "SPL"),
           ("mean_min_clearance", "min clearance [m]"), ("decision_ms_median", "decision [ms]")]

#: The evaluation suites of the benchmark, in the order of its list (`configs/suites/benchmark.yaml`).
EVAL_SUITES = ["rocks-eval", "columns-eval", "traps-eval", "currents-eval", "clutter-eval", "decoys-eval"]

TWO_CORES = "the project's 2-core CPU machine"
UNRECORDED = "machine not recorded"


def _cell(row: dict[str, Any], key: str) -> str:
    value = row[key]
    if key.endswith("_rate"):
        lo, hi = row[f"{key}_ci95"]
        return f"{value:.2f} [{lo:.2f}, {hi:.2f}]"
    return f"{value:.2f}" if isinstance(value, float) else str(value)


def markdown_table(rows: list[dict[str, Any]], name: Callable[[str], str] = str) -> str:
    """One line per (policy, suite), suites first; rates with their 95 % Wilson intervals."""
    lines = ["| suite | policy | episodes | " + " | ".join(c[1] for c in COLUMNS) + " |",
             "|---|---|---:|" + "---:|" * len(COLUMNS)]
    order = {p: i for i, p in enumerate(dict.fromkeys(r["policy"] for r in rows))}
    for r in sorted(rows, key=lambda r: (r["suite"], order[r["policy"]])):
        cells = " | ".join(_cell(r, c[0]) for c in COLUMNS)
        lines.append(f"| {r['suite']} | {name(r['policy'])} | {r['episodes']} | {cells} |")
    return "\n".join(lines)


def load_rows(folders: list[Path]) -> tuple[list[dict[str, Any]], list[list[str]]]:
    """The result rows and commands of ``sparus-gym evaluate`` output folders."""
    runs = [json.loads((folder / "results.json").read_text()) for folder in folders]
    return [row for r in runs for row in r["results"]], [r["command"] for r in runs]


def success_rates(folders: list[Path]) -> dict[str, dict[str, float]]:
    """Policy → suite (by stem) → success rate in ``sparus-gym evaluate`` output folders, with ``all``
    the rate over every episode of the policy's suites."""
    rows, _ = load_rows(folders)
    rates: dict[str, dict[str, float]] = {}
    for policy in dict.fromkeys(r["policy"] for r in rows):
        mine = [r for r in rows if r["policy"] == policy]
        rates[policy] = {Path(r["suite"]).stem: r["success_rate"] for r in mine}
        rates[policy]["all"] = sum(r["success_rate"] * r["episodes"] for r in mine) / sum(r["episodes"] for r in mine)
    return rates


def display_command(argv: list[str] | str) -> str:
    """A results file's command as a reader would type it: ``sparus-gym`` for the program, no ``--out``
    (where that machine wrote the files; the committed copy is named beside the table), and a run
    folder's model as ``runs/<run>/...`` (``sparus-gym train``'s default ``--out``)."""
    if isinstance(argv, str):
        argv = shlex.split(argv)
    args: list[str] = []
    skip = False
    for arg in argv[1:]:
        if skip:
            skip = False
            continue
        if arg == "--out":
            skip = True
            continue
        if arg.startswith("/") and "/runs/" in arg:
            arg = "runs/" + arg.split("/runs/", 1)[1]
        args.append(arg)
    return shlex.join(["sparus-gym", *args])


@dataclass(frozen=True)
class Source:
    """Rows of one table from one committed result: a folder under ``docs/results/`` or a shipped
    agent's scores in ``agents/manifest.json``."""

    policy: str  # the policy as the results file (or the manifest) names it
    label: str  # the name of its row in the table
    folder: str | None = None  # docs/results/<folder>/results.json
    agent: str | None = None  # instead of a folder: agents/manifest.json's scores of this shipped agent
    version: str | None = None  # the package version, for results files that do not record it
    machine: str = UNRECORDED  # TWO_CORES only where the README or the changelog says so
    # For a shipped agent, whose scores the manifest may replace: the machine of each version's run.
    machines: tuple[tuple[str, str], ...] = ()

    def machine_of(self, version: str) -> str:
        version = version.split(",")[0]  # "0.13.0.dev0, on an earlier DWA…" (see source_rows)
        return dict(self.machines).get(version, self.machine if self.agent is None else UNRECORDED)

    def where(self) -> str:
        return f"docs/results/{self.folder}/" if self.folder else "agents/manifest.json"


def _results(folder: str) -> dict[str, Any]:
    return json.loads((RESULTS / folder / "results.json").read_text())


def source_rows(source: Source) -> tuple[dict[str, dict[str, Any]], str, str]:
    """Suite → row (success_rate, collision_rate, suite_version...), the command and the version."""
    if source.agent is not None:
        from sparus_gym.planning.move_base import stack_digest

        entry = json.loads(MANIFEST.read_text())[source.agent]
        scores, version = entry["scores"], entry["scores"]["version"]
        drives_on_dwa = entry.get("env_kwargs", {}).get("action_mode") == "dwa-residual"
        if drives_on_dwa and scores.get("dwa_stack") != stack_digest():
            version += ", on an earlier DWA than today's"  # it drives on the DWA: its scores are of that one
        return dict(scores["suites"]), display_command(scores["command"]), version
    results = _results(source.folder or "")
    rows = {r["suite"]: r for r in results["results"] if r["policy"] == source.policy}
    if not rows:
        raise ValueError(f"docs/results/{source.folder}: no results of {source.policy!r}")
    version = results.get("version") or source.version
    if version is None:
        raise ValueError(f"docs/results/{source.folder}: the results file records no version; give the Source one")
    return rows, display_command(results["command"]), version


def _provenance(sources: list[Source], intro: str) -> str:
    """Where the rows come from: one line per command, with its version, machine and results."""
    groups: dict[tuple[str, str, str, str], list[str]] = {}
    for s in sources:
        _, command, version = source_rows(s)
        groups.setdefault((command, version, s.machine_of(version), s.where()), []).append(s.label)
    lines = [intro]
    for (command, version, machine, where), labels in groups.items():
        lines.append(f"- {', '.join(dict.fromkeys(labels))}: `{command}`, sparus-gym {version}, {machine} "
                     f"(`{where}`)")
    return "\n".join(lines)


GENERATED = "Generated by `python scripts/results_table.py --write` from"


def grid_table(sources: list[Source], bold: frozenset[str] = frozenset()) -> str:
    """Success / collision rate per evaluation suite, a row per source, with the mean success over
    the suites it has (each suite counted once, as `--suite benchmark`'s summary) and its version."""
    head = ["policy", *(s.removesuffix("-eval") for s in EVAL_SUITES), "mean success", "version"]
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * len(EVAL_SUITES) + "---:|---|"]
    for s in sources:
        rows, _, version = source_rows(s)
        cells = [f"{rows[x]['success_rate']:.2f} / {rows[x]['collision_rate']:.2f}" if x in rows else "–"
                 for x in EVAL_SUITES]
        mean = (f"{sum(rows[x]['success_rate'] for x in EVAL_SUITES) / len(EVAL_SUITES):.3f}"
                if all(x in rows for x in EVAL_SUITES) else "–")
        newer = [f"{x} version {rows[x]['suite_version']}" for x in EVAL_SUITES
                 if rows.get(x, {}).get("suite_version", 1) > 1]
        label = f"**{s.label}**" if s.label in bold else s.label
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {mean} | {version}"
                     + (f" ({', '.join(newer)})" if newer else "") + " |")
    note = ("Success / collision rate on each evaluation suite (100 episodes per suite, seeds from 0); mean "
            "success over the six suites, each counted once; version: the sparus-gym that measured the row, "
            "with the suites whose maps were of a later version than 1. " + GENERATED + ":")
    return "\n".join(lines) + "\n\n" + _provenance(sources, note)


def summary_table(folder: str, version: str, machine: str) -> str:
    """The means over the benchmark's suites of each policy of one results file (`--suite benchmark`'s
    summary)."""
    results = _results(folder)
    lines = ["| policy | suites | mean success | mean collision | mean SPL |", "|---|---:|---:|---:|---:|"]
    for b in results["benchmarks"]:
        lines.append(f"| {b['policy']} | {len(b['suites'])} | {b['success_rate']:.3f} | {b['collision_rate']:.3f} | "
                     f"{b['spl']:.3f} |")
    source = Source(policy=results["benchmarks"][0]["policy"], label="every policy", folder=folder,
                    version=version, machine=machine)
    return "\n".join(lines) + "\n\n" + _provenance([source], GENERATED + ":")


def suite_table(sources: list[Source]) -> str:
    """Every metric per (suite, policy), the rates with their 95 % Wilson intervals."""
    rows = []
    labels = {}
    for s in sources:
        mine, _, _ = source_rows(s)
        rows += [dict(r, policy=f"{s.folder}:{s.policy}") for r in mine.values()]
        labels[f"{s.folder}:{s.policy}"] = s.label
    note = ("Rates with 95 % Wilson intervals; SPL against the hull's shortest path on the true map; decision: "
            "the median time of a `predict` call. " + GENERATED + ":")
    return markdown_table(rows, labels.__getitem__) + "\n\n" + _provenance(sources, note)


def seed_table(folder: str) -> str:
    """``scripts/seed_scores.py``'s table of the ``seed-scores.json`` it wrote in ``docs/results/<folder>/``:
    the scores over training seeds with their bootstrap intervals, and the command."""
    from sparus_gym.evaluation.aggregate import markdown_table as seed_markdown

    written = json.loads((RESULTS / folder / "seed-scores.json").read_text())
    return (seed_markdown(written["groups"]) + f"\n\n{GENERATED} `docs/results/{folder}/seed-scores.json`, "
            f"written by `{shlex.join(['python', *written['command']])}`.")


# --- The tables of the README and the documentation -------------------------------------------------

BASELINE_NAMES = ["dwa", "dwa-oracle", "apf", "vfh", "bug2", "reactive", "straight", "random"]


def _baselines(names: list[str]) -> list[Source]:
    """Rows of the 0.4.0 benchmark run of the eight baselines (README: 0.4.0, the 2-core machine)."""
    return [Source(policy=n, label=n, folder="benchmark-100", version="0.4.0", machine=TWO_CORES) for n in names]


SHIPPED = [
    Source(policy="ppo-dwa-residual", label="ppo-dwa-residual", agent="ppo-dwa-residual",
           machines=(("0.12.0", TWO_CORES), ("0.13.0.dev0", TWO_CORES))),
    Source(policy="ppo-mixed", label="ppo-mixed", agent="ppo-mixed", machines=(("0.13.0.dev0", TWO_CORES),)),
]
DWA_NOW = [Source(policy="dwa", label="dwa", folder="dwa-100-0.13", machine=TWO_CORES)]
DWA_012 = Source(policy="dwa", label="dwa", folder="dwa-100-0.12", version="0.12.0", machine=TWO_CORES)
LEARNED = [
    Source(policy="/work/runs/ppo-dwa-res-1/best_model.zip", label="ppo-dwa-residual, as shipped in 0.11.0",
           folder="ppo-dwa-res-1-100", version="0.11.0"),
    Source(policy="ppo-mixed", label="ppo-mixed, as shipped in 0.9.0", folder="ppo-mixed-v4-100", version="0.9.0",
           machine=TWO_CORES),
]
#: The benchmark scores of agents that were trained and not shipped (or shipped and since replaced).
TRIED = [
    Source(policy="ppo-mixed",
           label="ppo-mixed of 0.6.0–0.8.0: behaviour cloning + DAgger + PPO on `sectors`, 2.44M PPO steps",
           folder="ppo-mixed-v3-100", version="0.6.0"),
    Source(policy="/work/runs/ppo-arcs-ft-0/best_model.zip",
           label="ppo-mixed trained on, columns and currents maps 3× as often", folder="ppo-arcs-ft-0-100",
           version="0.10.0", machine=TWO_CORES),
    Source(policy="/work/runs/ppo-arcs-geo-0/best_model.zip",
           label=("ppo-mixed trained on, columns and currents maps 3× as often, progress along the true map's"
                  " shortest path"),
           folder="ppo-arcs-geo-0-100", version="0.10.0", machine=TWO_CORES),
    Source(policy="/work/runs/ppo-route-bc-0/best_model.zip",
           label="behaviour cloning + DAgger + PPO on `sectors-route`, 2M PPO steps", folder="ppo-route-100",
           version="0.8.0", machine=TWO_CORES),
    Source(policy="/work/runs/ppo-costmap-drift-bc-0/best_model.zip",
           label="behaviour cloning + DAgger + PPO on `costmap-drift`, 1M PPO steps",
           folder="ppo-costmap-drift-100", version="0.7.0", machine=TWO_CORES),
    Source(policy="/work/runs/ppo-mixed-bc-1/best_model.zip",
           label="ppo-mixed of 0.5.0: behaviour cloning + DAgger + PPO on `sectors`, 500k PPO steps",
           folder="agents-benchmark-100", version="0.5.0"),
    Source(policy="/work/runs/ppo-mixed-0/best_model.zip", label="PPO from scratch on `sectors` (`mixed`), 1.24M steps",
           folder="agents-benchmark-100", version="0.5.0"),
    Source(policy="ppo-mixed", label="the first ppo-mixed (0.1.0), trained on rocks and columns only",
           folder="agents-benchmark-100", version="0.5.0"),
]

TABLES: dict[str, Callable[[], str]] = {
    # The benchmark's headline: the shipped agents' scores and the baselines' latest full runs.
    "headline": lambda: grid_table([*SHIPPED, *DWA_NOW, *_baselines(BASELINE_NAMES[1:])],
                                   bold=frozenset({"ppo-dwa-residual", "ppo-mixed", "dwa"})),
    "baselines-summary": lambda: summary_table("benchmark-100", "0.4.0", TWO_CORES),
    "baselines": lambda: suite_table(_baselines(BASELINE_NAMES)),
    "dwa-0.12": lambda: suite_table([DWA_012]),
    "current": lambda: suite_table([
        Source(policy="ppo-dwa-residual", label="ppo-dwa-residual", folder="ppo-dwa-residual-100-0.13",
               machine=TWO_CORES),
        Source(policy="ppo-mixed", label="ppo-mixed", folder="ppo-mixed-100-0.13", machine=TWO_CORES),
        *DWA_NOW]),
    "learned": lambda: grid_table([*LEARNED, *_baselines(["dwa", "dwa-oracle", "vfh", "reactive"])],
                                  bold=frozenset({"ppo-dwa-residual, as shipped in 0.11.0"})),
    "tried": lambda: grid_table([*TRIED, *_baselines(["dwa"])]),
    "seeds-example": lambda: seed_table("ppo-mixed-seed-scores-0.13"),
}


# --- The marked tables in Markdown files ------------------------------------------------------------

# The body never crosses another marker, so an empty table (two markers in a row) stays where it is.
BLOCK = re.compile(r"<!-- table: (?P<name>[\w.-]+) -->\n(?P<body>(?:(?!<!-- (?:end )?table).)*?)<!-- end table -->",
                   re.S)


def doc_files(root: Path = ROOT) -> list[Path]:
    """The Markdown files whose tables are generated: the README and the documentation's pages."""
    files = {p for g in DOC_GLOBS for p in root.glob(g) if "_build" not in p.parts}
    return sorted(files)


def marked_tables(text: str) -> Iterator[tuple[str, str]]:
    """(name, table) of every marked table of a Markdown text, the table as `render` gives it."""
    for m in BLOCK.finditer(text):
        yield m["name"], m["body"].removesuffix("\n")


def render(name: str) -> str:
    if name not in TABLES:
        raise KeyError(f"no table {name!r}; the tables: {', '.join(TABLES)}")
    return TABLES[name]()


def rewrite(text: str) -> str:
    """The text with every marked table regenerated."""
    return BLOCK.sub(lambda m: f"<!-- table: {m['name']} -->\n{render(m['name'])}\n<!-- end table -->", text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="*", type=Path, help="`sparus-gym evaluate` output folders")
    parser.add_argument("--table", choices=sorted(TABLES), help="print one of the documentation's tables")
    parser.add_argument("--write", action="store_true", help="regenerate the marked tables of README.md and docs/")
    parser.add_argument("--check", action="store_true", help="exit 1 if a marked table differs from its results")
    args = parser.parse_args()
    if args.write or args.check:
        stale = []
        for path in doc_files():
            text = path.read_text()
            new = rewrite(text)
            if new != text:
                stale.append(path.relative_to(ROOT))
                if args.write:
                    path.write_text(new)
        verb = "rewrote" if args.write else "out of date:"
        print(f"{verb} {', '.join(map(str, stale))}" if stale else "every table is up to date")
        if args.check and stale:
            sys.exit(1)
        return
    if args.table:
        print(render(args.table))
        return
    if not args.folders:
        parser.error("give result folders, --table, --write or --check")
    rows, commands = load_rows(args.folders)
    print(markdown_table(rows))
    for c in commands:
        print(f"\n`{' '.join(c)}`")


if __name__ == "__main__":
    main()
