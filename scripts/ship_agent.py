"""Ship a trained agent: copy its model and statistics into agents/, record their SHA-256 in the
manifest, and write its model card from the run folder and a `sparus-gym evaluate` results folder.

    python scripts/ship_agent.py runs/ppo-mixed-0 ppo-mixed --results results/ppo-mixed-100 \
        --results docs/results/benchmark-100 --reference results/dwa-val

First run without ``--results`` to ship the files, evaluate the shipped agent by name, then run
again with ``--results``: the folders (repeatable) must hold the agent (evaluated by the path of its model
or by its name) and the baselines, evaluated with the same ``--seed`` and env config, so all met the
same maps and seeds; the card's table has every policy on every suite found. ``--reference`` (a
baseline evaluated on the validation suites, as ``scripts/plot_validation.py`` takes) draws its rates
beside the validation curve and dates the first validation at which the agent reached them.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
from pathlib import Path
from typing import Any

import yaml
from results_table import load_rows, markdown_table, success_rates  # scripts/ is on the path when run as a script
from sparus_gym.agents import sha256
from sparus_gym.baselines import BASELINES

from sparus_gym.config import config_to_dict, make_config
from sparus_gym.evaluation.models import vecnormalize_path
from sparus_gym.evaluation.plots import plot_validation

AGENTS = Path(__file__).resolve().parent.parent / "agents"
def _summary(run: Path) -> dict[str, Any]:
    """The run's summary.json or, for a run killed before it could write one, the same figures from its
    TensorBoard event files (one per training session; wall time from the first to the last event)."""
    if (run / "summary.json").is_file():
        return json.loads((run / "summary.json").read_text())
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    sessions = []
    for file in sorted(run.glob("tb/*/events.out.tfevents.*")):
        acc = EventAccumulator(str(file))
        acc.Reload()
        events = acc.Scalars("time/fps")
        sessions.append({"steps": events[-1].step, "wall_s": round(events[-1].wall_time - events[0].wall_time, 1)})
    wall = sum(s["wall_s"] for s in sessions)
    line = (f"{run.name}: {sessions[-1]['steps']} steps in {wall / 60:.1f} min over {len(sessions)} session(s) "
            "(from the TensorBoard events: the run was stopped before writing summary.json)")
    return {"steps": sessions[-1]["steps"], "wall_s": wall, "line": line, "sessions": sessions}


def _validation(run: Path, name: str, reference: Path | None) -> tuple[str, str]:
    """Draw the run's validation curve into agents/ beside the reference's rates; the figure's file
    name and a sentence on when the agent first reached the reference's overall validation rate."""
    rates = success_rates([reference]) if reference is not None else {}
    figure = f"{name}-validation.png"
    plot_validation({name: run / "evaluations.csv"}, AGENTS / figure, rates)
    parity = ""
    with open(run / "evaluations.csv") as f:
        evaluations = list(csv.DictReader(f))
    for policy, by_suite in rates.items():
        reached = [r for r in evaluations if float(r["success_rate"]) >= by_suite["all"]]
        when = (f"first reached at {int(reached[0]['timesteps']):,} steps, {float(reached[0]['time_s']) / 60:.1f} min "
                "into training" if reached else "not reached")
        parity += f"\n\n{policy}'s validation success rate ({by_suite['all']:.3f} on the same episodes) was {when}."
    return figure, parity


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="run folder of `sparus-gym train`")
    parser.add_argument("name", help="agent name, e.g. ppo-mixed")
    parser.add_argument("--results", type=Path, action="append",
                        help="`sparus-gym evaluate` output folder (repeatable); without it only the files ship")
    parser.add_argument("--model", default="best_model.zip", help="model in the run folder (default: best_model.zip)")
    parser.add_argument("--hardware", default="", help="the machine that trained it, in words")
    parser.add_argument("--notes", default="", help="what was tried, in Markdown, added to the card")
    parser.add_argument("--reference", type=Path,
                        help="`sparus-gym evaluate` folder of one baseline on the run's validation suites")
    args = parser.parse_args()

    model = args.run / args.model
    config = yaml.safe_load((args.run / "config.yaml").read_text())
    summary = _summary(args.run)
    files = {"model": (model, f"{args.name}.zip")}
    if vecnormalize_path(model).is_file():
        files["vecnormalize"] = (vecnormalize_path(model), f"{args.name}_vecnormalize.pkl")
    entry: dict[str, Any] = {"algo": config["algo"], "card": f"{args.name}.md", "env_kwargs": config["env_kwargs"],
                             "files": {}}
    for role, (src, dst) in files.items():
        shutil.copyfile(src, AGENTS / dst)
        entry["files"][role] = {"file": dst, "sha256": sha256(AGENTS / dst)}
    manifest_file = AGENTS / "manifest.json"
    manifest = json.loads(manifest_file.read_text()) if manifest_file.is_file() else {}
    manifest[args.name] = entry
    manifest_file.write_text(json.dumps(dict(sorted(manifest.items())), indent=2) + "\n")

    if not args.results:
        print(f"shipped {args.name}: {', '.join(e['file'] for e in entry['files'].values())} (no card: give --results)")
        return
    # Resolved again by this version, so that a field added since (with its default) does not count.
    configs = {json.dumps(config_to_dict(make_config(json.loads((f / "results.json").read_text())["env_config"])),
                          sort_keys=True) for f in args.results}
    if len(configs) > 1:
        raise SystemExit("the results folders were evaluated with different env configs")
    rows, eval_commands = load_rows(args.results)
    evaluated = [r["policy"] for r in rows if r["policy"] != "dwa"]
    keys = [p for p in evaluated if p == args.name or Path(p).resolve() == model.resolve()]
    if not keys:
        raise SystemExit(f"{args.results}: no results of {model} or {args.name} (only {sorted(set(evaluated))})")
    baselines = [p for p in dict.fromkeys(r["policy"] for r in rows) if p in BASELINES]
    suites = [r for r in rows if r["policy"] in (*baselines, keys[0])]
    curve, parity = _validation(args.run, args.name, args.reference)
    pretrain = args.run / "pretrain" / "pretrain.csv"
    pretraining = "" if not pretrain.is_file() else f"""
Pretraining (`pretrain/pretrain.csv`: round 0 behaviour cloning, then DAgger rounds; held-out action error
on episodes not fitted; validation rates of the policy after each round):

```
{pretrain.read_text().strip()}
```
"""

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

{pretraining}
Validation during training (`evaluations.csv`; time is wall time since the start of training, pretraining
included):

```
{evaluations}
```

![validation curve]({curve}){parity}

## Scores (test suites, beside the baselines on the same seeds)

Measured with {' and '.join(f"`{' '.join(c)}`" for c in eval_commands)} (same seeds):

{markdown_table(suites, lambda p: p if p in baselines else args.name)}

Rates with 95 % Wilson intervals.
{args.notes}
"""
    (AGENTS / f"{args.name}.md").write_text(card)
    print(f"shipped {args.name}: {', '.join(e['file'] for e in entry['files'].values())}, card {args.name}.md")


if __name__ == "__main__":
    main()
