"""Validation curves of training runs, beside a baseline's rates on the same validation maps.

    sparus-gym evaluate --policy dwa --suite rocks-val --suite columns-val ... --episodes 20 --out results/dwa-val
    python scripts/plot_validation.py runs/ppo-mixed-0 runs/ppo-mixed-bc-0 --reference results/dwa-val \
        --out docs/figures/validation.png

The reference must be evaluated with ``--seed 0`` and as many episodes as the runs' ``eval.episodes``:
training validates episode i of a suite on its i-th map with seed i, so both then meet the same episodes.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from results_table import success_rates  # scripts/ is on the path when run as a script

from sparus_gym.evaluation.plots import plot_validation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders of `sparus-gym train`")
    parser.add_argument("--reference", type=Path, action="append", default=[],
                        help="`sparus-gym evaluate` output folder on the validation suites (repeatable)")
    parser.add_argument("--out", type=Path, required=True, help="PNG file to write")
    args = parser.parse_args()
    for run in args.runs:
        if not (run / "evaluations.csv").is_file():
            raise SystemExit(f"{run}: no evaluations.csv (not a run folder, or no validation yet)")
    reference = success_rates(args.reference)
    plot_validation({run.name: run / "evaluations.csv" for run in args.runs}, args.out, reference)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
