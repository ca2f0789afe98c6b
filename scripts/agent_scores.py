"""Record a shipped agent's benchmark scores in agents/manifest.json from a `sparus-gym evaluate` results file.

    python scripts/agent_scores.py ppo-mixed docs/results/ppo-mixed-100/results.json

Several results files (one evaluate per suite, say) are merged; they must be of one package version.

`sparus-gym list agents` shows these scores only for the suites whose maps are still the version they
were measured on. A results file that records neither the package version nor the suites' versions
(one written before 0.13.0) needs `--legacy-version VERSION` to state the package version; its suites'
version is then taken as 1.
"""

from __future__ import annotations

import argparse
import json
import shlex
from pathlib import Path
from typing import Any

MANIFEST = Path(__file__).resolve().parent.parent / "agents" / "manifest.json"


def scores(agent: str, results: dict[str, Any], legacy_version: str | None, drives_on_dwa: bool = False
           ) -> dict[str, Any]:
    """The manifest's ``scores`` entry of ``agent`` from a results file's content; an agent that
    ``drives_on_dwa`` also records the digest of the DWA stack it was measured with."""
    version = results.get("version") or legacy_version
    if version is None:
        raise SystemExit("the results file records no package version: give --legacy-version")
    if drives_on_dwa and "dwa_stack" not in results:
        raise SystemExit(f"{agent} drives on the DWA and the results file records no digest of the DWA stack "
                         "it was measured with (written before evaluate recorded it): evaluate it again")
    rows = [r for r in results["results"] if r["policy"] == agent and r["suite"].endswith("-eval")]
    if not rows:
        raise SystemExit(f"the results file has no evaluation suite scored for {agent!r}")
    suites = {}
    for r in rows:
        suite_version = r.get("suite_version", 1 if legacy_version else None)
        if suite_version is None:
            raise SystemExit(f"{r['suite']}: the results file records no suite version")
        suites[r["suite"]] = {"suite_version": suite_version, "episodes": r["episodes"],
                              "success_rate": r["success_rate"], "collision_rate": r["collision_rate"]}
    argv = results["command"]
    if isinstance(argv, list):
        # Where the results were written is of that machine, not of the measurement.
        args = [a for i, a in enumerate(argv[1:]) if a != "--out" and (i == 0 or argv[i] != "--out")]
        command = shlex.join(["sparus-gym", *args])
    else:
        command = str(argv)
    entry = {"version": version, "command": command, "suites": suites}
    if drives_on_dwa:
        entry["dwa_stack"] = results["dwa_stack"]
    return entry


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("agent", help="shipped agent name, as the results file names its policy")
    parser.add_argument("results", type=Path, nargs="+", help="results.json of `sparus-gym evaluate` (one or more)")
    parser.add_argument("--legacy-version", help="package version of a results file that does not record it")
    args = parser.parse_args()
    manifest = json.loads(MANIFEST.read_text())
    if args.agent not in manifest:
        raise SystemExit(f"no shipped agent {args.agent!r}; shipped: {', '.join(sorted(manifest))}")
    drives_on_dwa = manifest[args.agent].get("env_kwargs", {}).get("action_mode") == "dwa-residual"
    parts = [scores(args.agent, json.loads(f.read_text()), args.legacy_version, drives_on_dwa) for f in args.results]
    for key, what in (("version", "package versions"), ("dwa_stack", "DWA stacks")):
        if len({p.get(key) for p in parts}) > 1:
            raise SystemExit(f"the results files are of different {what}: "
                             + ", ".join(f"{f}: {p.get(key)}" for f, p in zip(args.results, parts, strict=True)))
    merged = {"version": parts[0]["version"], "command": " && ".join(dict.fromkeys(p["command"] for p in parts)),
              "suites": {k: v for p in parts for k, v in p["suites"].items()}}
    if drives_on_dwa:
        merged["dwa_stack"] = parts[0]["dwa_stack"]
    manifest[args.agent]["scores"] = merged
    MANIFEST.write_text(json.dumps(manifest, indent=2) + "\n")
    print(f"{args.agent}: {len(manifest[args.agent]['scores']['suites'])} suites recorded in {MANIFEST}")


if __name__ == "__main__":
    main()
