"""Scores of a training recipe over its seeds, with stratified-bootstrap 95 % intervals (rliable).

    python scripts/seed_scores.py --label ppo-mixed runs/s0/eval runs/s1/eval runs/s2/eval
    python scripts/seed_scores.py --label a A0/ A1/ A2/ --label b B0/ B1/ B2/ --out results/seeds/
    python scripts/seed_scores.py docs/results/ppo-mixed-100-0.13     # one seed, labelled by its policy

Each argument after a label is the ``sparus-gym evaluate`` results folder (or its results.json) of one
training seed; every seed of a label must be scored on the same suites, episodes and env seeds. Prints,
per suite, the mean success and the IQM of SPL over seeds × episodes, and over the benchmark the IQM of
the per-(seed, suite) success rates, each with its 95 % interval (``sparus_gym.evaluation.aggregate``
says what the intervals are over); ``--out`` also writes seed-scores.json, seed-scores.md and
seed-scores.png there (the JSON with this command, which ``scripts/results_table.py`` cites when
the docs show its table). Needs ``pip install "sparus-gym[stats]"``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sparus_gym.evaluation.aggregate import aggregate, load_run, markdown_table, plot_intervals


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="*", type=Path,
                        help="results folders of one recipe's seeds, labelled by their policy")
    parser.add_argument("--label", nargs="+", action="append", default=[], metavar=("NAME", "RESULTS"),
                        help="a label and the results folders of its seeds (repeat to compare recipes)")
    parser.add_argument("--policy", help="the policy to read where a results folder holds several")
    parser.add_argument("--reps", type=int, default=10_000, help="bootstrap resamples (default: 10000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the bootstrap (default: 0)")
    parser.add_argument("--out", type=Path, help="folder to write seed-scores.json, .md and .png into")
    args = parser.parse_args(argv)
    groups: list[tuple[str | None, list[Path]]] = [(None, args.results)] if args.results else []
    for name, *paths in args.label:
        if not paths:
            parser.error(f"--label {name}: give the results folders of its seeds after the name")
        groups.append((name, [Path(p) for p in paths]))
    if not groups:
        parser.error("give results folders, or --label NAME RESULTS...")
    try:
        results = []
        for name, paths in groups:
            runs = [load_run(p, args.policy) for p in paths]
            results.append(aggregate(runs, name or runs[0].policy, args.reps, args.seed))
    except ValueError as exc:
        raise SystemExit(f"seed_scores: {exc}") from exc
    table = markdown_table(results)
    print(table)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        command = ["scripts/seed_scores.py", *(sys.argv[1:] if argv is None else argv)]
        (args.out / "seed-scores.json").write_text(json.dumps({"command": command, "groups": results}, indent=2)
                                                   + "\n")
        (args.out / "seed-scores.md").write_text(table + "\n")
        plot_intervals(results, args.out / "seed-scores.png")
        print(f"\nwrote seed-scores.json, seed-scores.md and seed-scores.png in {args.out}")


if __name__ == "__main__":
    main()
