"""Ship a trained agent: copy its model and statistics into agents/, record their SHA-256 in the
manifest, and write its model card from the run folder and a `sparus-gym evaluate` results folder.

    python scripts/ship_agent.py runs/ppo-mixed-0 ppo-mixed --results results/ppo-mixed-100

The results folders (``--results``, repeatable) must hold the agent (evaluated by the path of its model
or by its name) and `dwa` on rocks-eval and columns-eval, evaluated with the same ``--seed`` and env
config, so both met the same maps and seeds.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path
from typing import Any

import yaml
from sparus_gym.agents import sha256

from sparus_gym.models import vecnormalize_path

AGENTS = Path(__file__).resolve().parent.parent / "agents"
COLUMNS = [("success_rate", "success"), ("collision_rate", "collision"), ("out_of_bounds_rate", "out of bounds"),
           ("timeout_rate", "timeout"), ("spl", "SPL"), ("mean_min_clearance", "min clearance [m]"),
           ("decision_ms_median", "decision [ms]")]


def _fmt(row: dict[str, Any], key: str) -> str:
    value = row[key]
    if key.endswith("_rate"):
        lo, hi = row[f"{key}_ci95"]
        return f"{value:.2f} [{lo:.2f}, {hi:.2f}]"
    return f"{value:.2f}" if isinstance(value, float) else str(value)


def score_table(results: dict[str, Any], model: str) -> str:
    """Markdown table of the agent beside dwa on each suite of ``results``."""
    lines = ["| policy | suite | episodes | " + " | ".join(c[1] for c in COLUMNS) + " |",
             "|---|---|---:|" + "---:|" * len(COLUMNS)]
    rows = [r for r in results["results"] if r["policy"] in ("dwa", model)]
    for r in sorted(rows, key=lambda r: (r["suite"], r["policy"] != "dwa")):
        name = "dwa" if r["policy"] == "dwa" else "this agent"
        cells = " | ".join(_fmt(r, c[0]) for c in COLUMNS)
        lines.append(f"| {name} | {r['suite']} | {r['episodes']} | {cells} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="run folder of `sparus-gym train`")
    parser.add_argument("name", help="agent name, e.g. ppo-mixed")
    parser.add_argument("--results", type=Path, action="append", required=True,
                        help="`sparus-gym evaluate` output folder (repeatable)")
    parser.add_argument("--model", default="best_model.zip", help="model in the run folder (default: best_model.zip)")
    parser.add_argument("--hardware", required=True, help="the machine that trained it, in words")
    parser.add_argument("--notes", default="", help="what was tried, in Markdown, added to the card")
    args = parser.parse_args()

    model = args.run / args.model
    config = yaml.safe_load((args.run / "config.yaml").read_text())
    summary = json.loads((args.run / "summary.json").read_text())
    runs = [json.loads((folder / "results.json").read_text()) for folder in args.results]
    if len({json.dumps(r["env_config"], sort_keys=True) for r in runs}) > 1:
        raise SystemExit("the results folders were evaluated with different env configs")
    results = {"results": [row for r in runs for row in r["results"]], "commands": [r["command"] for r in runs]}
    evaluated = [r["policy"] for r in results["results"] if r["policy"] != "dwa"]
    keys = [p for p in evaluated if p in (str(model), args.name) or Path(p).name == model.name]
    if not keys:
        raise SystemExit(f"{args.results}: no results of {model} or {args.name} (only {sorted(set(evaluated))})")
    policy_key = keys[0]

    files = {"model": (model, f"{args.name}.zip")}
    if vecnormalize_path(model).is_file():
        files["vecnormalize"] = (vecnormalize_path(model), f"{args.name}_vecnormalize.pkl")
    entry: dict[str, Any] = {"algo": config["algo"], "card": f"{args.name}.md", "files": {}}
    for role, (src, dst) in files.items():
        shutil.copyfile(src, AGENTS / dst)
        entry["files"][role] = {"file": dst, "sha256": sha256(AGENTS / dst)}
    manifest_file = AGENTS / "manifest.json"
    manifest = json.loads(manifest_file.read_text()) if manifest_file.is_file() else {}
    manifest[args.name] = entry
    manifest_file.write_text(json.dumps(dict(sorted(manifest.items())), indent=2) + "\n")

    commands = (args.run / "command.txt").read_text().strip().splitlines()
    evaluations = (args.run / "evaluations.csv").read_text().strip()
    card = f"""# {args.name}

{config['algo'].upper()} agent for `SparusMSIS-v0` ({config['policy']}, env kwargs `{config['env_kwargs']}`),
shipped as `{args.name}.zip`{' with its VecNormalize statistics' if 'vecnormalize' in files else ''}; load it with
`sparus-gym evaluate --policy {args.name} ...` (checked against the SHA-256 in `manifest.json` first).

## Training

- Command(s), run from the repository root (the second and later ones resumed the run):
{chr(10).join(f'  - `{c}`' for c in commands)}
- Total steps: {summary['steps']}; wall time {summary['wall_s'] / 60:.1f} min; {summary['line']}
- Hardware: {args.hardware}
- Model shipped: `{args.model}` of the run (the best validation success rate; validation maps
  `{', '.join(config['eval']['suites'])}` are disjoint from training and from the test suites).

Resolved config:

```yaml
{yaml.safe_dump(config, sort_keys=False).strip()}
```

Validation during training (`evaluations.csv`; time is wall time since the start of training):

```
{evaluations}
```

## Scores (test suites, beside `dwa` on the same seeds)

Measured with {' and '.join(f"`{' '.join(c)}`" for c in results['commands'])} (same seeds):

{score_table(results, policy_key)}

Rates with 95 % Wilson intervals.
{args.notes}
"""
    (AGENTS / f"{args.name}.md").write_text(card)
    print(f"shipped {args.name}: {', '.join(e['file'] for e in entry['files'].values())}, card {args.name}.md")


if __name__ == "__main__":
    main()
