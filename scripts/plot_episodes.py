"""Draw chosen episodes of a suite, several policies on one map each (``sparus-gym evaluate --plot N
--compare`` draws the first N; this draws any, e.g. the failures an episodes.csv lists).

    python scripts/plot_episodes.py --suite columns-eval --episode 2 --episode 20 --policy ppo-mixed \
        --policy dwa --out docs/results/ppo-mixed-v4-failures

Episode i is run as ``sparus-gym evaluate --seed 0`` runs it: the suite's i-th map, reset with seed i.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import gymnasium as gym

from sparus_gym.evaluation.episodes import Target, make_policy, run_episode
from sparus_gym.evaluation.plots import plot_comparison


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--suite", required=True, help="shipped suite or suite YAML")
    parser.add_argument("--episode", type=int, action="append", required=True, help="episode index (repeatable)")
    parser.add_argument("--policy", action="append", required=True, help="baseline, agent or model zip (repeatable)")
    parser.add_argument("--out", type=Path, required=True, help="folder for <suite>-<episode>.png")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    target = Target("suite", args.suite)
    policies: list[tuple[str, Any, dict[str, Any]]] = [(spec, *make_policy(spec)) for spec in args.policy]
    for episode in args.episode:
        results = []
        for spec, policy, modes in policies:
            env = gym.make("SparusMSIS-v0", **modes, **target.env_kwargs())
            result = run_episode(policy, env, spec, target, episode, episode, keep_trace=True)
            print(f"{args.suite} episode {episode}: {spec} {result.outcome} after {result.steps} steps")
            results.append(result)
        path = args.out / f"{Path(args.suite).stem}-{episode}.png"
        plot_comparison(results, path)
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
