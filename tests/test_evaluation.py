"""Learned policies evaluated on the batched env give exactly the results of one episode at a time."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import sparus_gym  # noqa: F401 (registers the env)
from sparus_gym.evaluation import episodes as evaluation
from sparus_gym.evaluation.episodes import Target, evaluate, make_policy, run_batched, run_episode


def _same(a, b) -> bool:
    keep = ("episode", "seed", "map_seed", "map_name", "outcome", "steps", "time_s", "path_length", "shortest_path",
            "min_clearance", "total_reward", "total_cost")
    return all(getattr(a, k) == getattr(b, k) for k in keep)


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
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


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_evaluate_splits_learned_episodes_over_batches_and_workers_with_the_same_results(monkeypatch):
    one = evaluate("ppo-mixed", Target("map", "breakwater"), 3, seed=7)
    monkeypatch.setattr(evaluation, "BATCH", 2)  # two batch jobs: episodes 0-1 and 2
    spread = evaluate("ppo-mixed", Target("map", "breakwater"), 3, seed=7, workers=2)
    assert [r.row() for r in one] == [r.row() | {"decision_ms_median": a.decision_ms_median}
                                      for r, a in zip(spread, one, strict=True)]


WALL = """name: wall
size: [100.0, 60.0]
altitude: 4.0
start: {x: 5.0, y: 30.0, heading: 0.0}
goal: {x: 95.0, y: 30.0, radius: 2.5}
current: {speed: 0.0, direction: 0.0}
obstacles:
- {shape: polygon, points: [[48, -1], [52, -1], [52, 61], [48, 61]], height: 10.0}
"""


def test_a_suite_listing_a_map_the_hull_cannot_cross_is_refused_naming_the_suite_and_the_map(tmp_path, capsys):
    import shutil

    from sparus_gym.cli import main
    from sparus_gym.resources import shipped_file

    shutil.copyfile(str(shipped_file("maps", "breakwater")), tmp_path / "breakwater.yaml")
    (tmp_path / "wall.yaml").write_text(WALL)
    (tmp_path / "mysuite.yaml").write_text("name: mysuite\nmaps: [breakwater.yaml, wall.yaml]\n")
    suite = str(tmp_path / "mysuite.yaml")
    with pytest.raises(ValueError, match=r"suite 'mysuite' .*wall\.yaml: no route from start to goal clears the hull"):
        evaluate("straight", Target("suite", suite), 2)
    # The same check as a map given alone, and the CLI says it in one line, exit status 1, writing nothing.
    with pytest.raises(ValueError, match=r"wall\.yaml: no route from start to goal clears the hull"):
        evaluate("straight", Target("map", str(tmp_path / "wall.yaml")), 1)
    out = tmp_path / "out"
    assert main(["evaluate", "--policy", "dwa", "--suite", suite, "--episodes", "2", "--out", str(out)]) == 1
    assert "mysuite" in capsys.readouterr().err
    assert not (out / "results.json").exists()
    # Only the maps the episodes use are checked: the first episode's map is passable.
    (result,) = evaluate("straight", Target("suite", suite), 1)
    assert result.map_name == "breakwater"
