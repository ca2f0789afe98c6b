"""Learned policies evaluated on the batched env give exactly the results of one episode at a time."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import sparus_gym  # noqa: F401 (registers the env)
from sparus_gym import evaluation
from sparus_gym.evaluation import Target, evaluate, make_policy, run_batched, run_episode


def _same(a, b) -> bool:
    keep = ("episode", "seed", "map_seed", "map_name", "outcome", "steps", "time_s", "path_length", "shortest_path",
            "min_clearance", "total_reward", "total_cost")
    return all(getattr(a, k) == getattr(b, k) for k in keep)


def test_batched_evaluation_equals_one_episode_at_a_time():
    policy, modes = make_policy("ppo-mixed")
    target = Target("suite", "columns-eval")
    env = gym.make("SparusMSIS-v0", **modes, **target.env_kwargs())
    alone = [run_episode(policy, env, "ppo-mixed", target, i, 100 + i, keep_trace=i == 2) for i in range(5)]
    # Three slots for five episodes: slots are reused, and episodes run beside different neighbours.
    together = run_batched(policy, "ppo-mixed", target, list(range(5)), 100, batch=3, keep_trace={2})
    assert [r.episode for r in together] == list(range(5))
    for a, b in zip(alone, together, strict=True):
        assert _same(a, b), (a, b)
    assert np.array_equal(np.array(alone[2].trace["pose"]), np.array(together[2].trace["pose"]))
    assert sum(r.steps for r in alone) > 200  # real episodes, not instant ends


def test_evaluate_splits_learned_episodes_over_batches_and_workers_with_the_same_results(monkeypatch):
    one = evaluate("ppo-mixed", Target("map", "breakwater"), 3, seed=7)
    monkeypatch.setattr(evaluation, "BATCH", 2)  # two batch jobs: episodes 0-1 and 2
    spread = evaluate("ppo-mixed", Target("map", "breakwater"), 3, seed=7, workers=2)
    assert [r.row() for r in one] == [r.row() | {"decision_ms_median": a.decision_ms_median}
                                      for r, a in zip(spread, one, strict=True)]
