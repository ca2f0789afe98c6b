"""Decision time of the DWA baseline, and a digest of every command it sends, on validation episodes.

    python scripts/dwa_timing.py --episodes 2

Each line names an episode (suite, index, steps, outcome) and the SHA-256 of its commands as float64
bytes, then the mean decision time over all of them. Run in two checkouts, it tells whether a change
to the stack changed what it does (the digests) and how much faster it decides (the mean), on the same
machine.
"""

from __future__ import annotations

import argparse
import hashlib
from typing import Any

import gymnasium as gym
import numpy as np

import sparus_gym  # noqa: F401  (registers the env)
from sparus_gym.evaluation.episodes import Target, make_policy, run_episode

SUITES = ("currents-val", "columns-val", "rocks-val", "traps-val", "clutter-val", "decoys-val")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="dwa", help="a scripted policy reading dict observations")
    parser.add_argument("--episodes", type=int, default=2, help="episodes per suite, from --first on")
    parser.add_argument("--first", type=int, default=0)
    parser.add_argument("--suite", action="append", help=f"suites (default: {', '.join(SUITES)})")
    args = parser.parse_args()
    policy, _ = make_policy(args.policy)
    predict = policy.predict
    digest = hashlib.sha256()

    def recorded(*a: Any, **k: Any) -> Any:
        action, state = predict(*a, **k)
        digest.update(np.asarray(action, dtype=np.float64).tobytes())
        return action, state

    policy.predict = recorded
    decisions: list[float] = []
    for suite in args.suite or SUITES:
        target = Target("suite", suite)
        env = gym.make("SparusMSIS-v0", obs_mode="dict", **target.env_kwargs())
        for episode in range(args.first, args.first + args.episodes):
            digest = hashlib.sha256()
            result = run_episode(policy, env, args.policy, target, episode, seed=episode)
            decisions += result.decision_ms
            print(f"{suite} {episode} {result.steps} {result.outcome} {digest.hexdigest()[:16]}", flush=True)
        env.close()
    print(f"mean decision {np.mean(decisions):.2f} ms over {len(decisions)} decisions")


if __name__ == "__main__":
    main()
