"""Markdown tables of `sparus-gym evaluate` results, for the README and the model cards.

    python scripts/results_table.py results/baselines-100 [more result folders...]
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

COLUMNS = [("success_rate", "success"), ("collision_rate", "collision"), ("out_of_bounds_rate", "out of bounds"),
           ("timeout_rate", "timeout"), ("aborted_rate", "aborted"), ("spl", "SPL"),
           ("mean_min_clearance", "min clearance [m]"), ("decision_ms_median", "decision [ms]")]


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="`sparus-gym evaluate` output folders")
    rows, commands = load_rows(parser.parse_args().folders)
    print(markdown_table(rows))
    for c in commands:
        print(f"\n`{' '.join(c)}`")


if __name__ == "__main__":
    main()
