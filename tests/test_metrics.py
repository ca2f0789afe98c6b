"""Benchmark metrics against hand-computed cases, and the evaluation CLI end to end."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from sparus_gym.cli import main
from sparus_gym.evaluation.metrics import classify, spl, wilson_interval

INFO = {"is_success": False, "collision": False, "out_of_bounds": False}


def test_outcome_classification():
    assert classify({**INFO, "is_success": True}, truncated=False) == "success"
    assert classify({**INFO, "collision": True}, truncated=False) == "collision"
    assert classify({**INFO, "out_of_bounds": True}, truncated=False) == "out_of_bounds"
    assert classify(INFO, truncated=True) == "timeout"
    assert classify(INFO, truncated=False, aborted=True) == "aborted"
    with pytest.raises(ValueError, match="has not ended"):
        classify(INFO, truncated=False)


def test_spl_on_a_hand_computed_case():
    # Two successes: one on the shortest path (1), one 25 % longer (0.8); a failure counts 0.
    assert spl([True, True, False], [100.0, 80.0, 90.0], [100.0, 100.0, 30.0]) == pytest.approx(1.8 / 3)
    # A path "shorter" than the grid's shortest path (grid metric) is capped at 1.
    assert spl([True], [100.0], [99.0]) == 1.0


def test_wilson_interval_on_known_counts():
    # 8 of 10 at 95 %: centre (0.8 + 1.92/10) / 1.384 = 0.7168, half-width 0.2263 (Wilson 1927).
    lo, hi = wilson_interval(8, 10)
    assert (lo, hi) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    assert wilson_interval(0, 100)[0] == 0.0 and wilson_interval(0, 100)[1] == pytest.approx(0.0370, abs=1e-4)
    assert wilson_interval(100, 100)[1] == pytest.approx(1.0)
    with pytest.raises(ValueError):
        wilson_interval(3, 0)


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_evaluate_cli_writes_results_and_reproduces_them(tmp_path):
    args = ["evaluate", "--policy", "reactive", "--policy", "straight", "--suite", "columns-eval",
            "--map", "breakwater", "--episodes", "2", "--seed", "3"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    assert main([*args, "--out", str(tmp_path / "b"), "--workers", "2"]) == 0
    a = json.loads((tmp_path / "a" / "results.json").read_text())
    b = json.loads((tmp_path / "b" / "results.json").read_text())
    assert len(a["results"]) == 4
    keys = {"policy", "suite", "episodes", "success_rate", "collision_rate", "timeout_rate", "success_rate_ci95",
            "collision_rate_ci95", "timeout_rate_ci95", "spl", "mean_path_length", "mean_time_to_goal",
            "mean_min_clearance", "decision_ms_median"}
    assert keys <= set(a["results"][0])
    strip = [{k: v for k, v in r.items() if k != "decision_ms_median"} for r in a["results"]]
    assert strip == [{k: v for k, v in r.items() if k != "decision_ms_median"} for r in b["results"]]
    with open(tmp_path / "a" / "episodes.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 8 and rows[0]["seed"] == "3" and rows[1]["seed"] == "4"
    assert {"outcome", "path_length", "time_s", "min_clearance", "total_reward", "total_cost"} <= set(rows[0])
    assert all(math.isfinite(float(r["shortest_path"])) for r in rows)


def test_evaluate_cli_summarises_a_benchmark_over_its_suites(tmp_path, capsys):
    import yaml

    for family in ("rocks", "clutter"):
        (tmp_path / f"{family}.yaml").write_text(yaml.safe_dump(
            {"name": f"{family}-two", "family": family, "seeds": {"start": 2_000_000_000, "count": 2}}))
    bench = tmp_path / "bench.yaml"
    bench.write_text(yaml.safe_dump({"name": "two-by-two", "suites": [str(tmp_path / "rocks.yaml"),
                                                                      str(tmp_path / "clutter.yaml")]}))
    assert main(["evaluate", "--policy", "straight", "--policy", "reactive", "--suite", str(bench), "--episodes", "2",
                 "--out", str(tmp_path / "out")]) == 0
    results = json.loads((tmp_path / "out" / "results.json").read_text())
    rocks, clutter = str(tmp_path / "rocks.yaml"), str(tmp_path / "clutter.yaml")  # suites are named as given
    assert [(r["policy"], r["suite"]) for r in results["results"]] == [
        ("straight", rocks), ("straight", clutter), ("reactive", rocks), ("reactive", clutter)]
    for policy, row in zip(("straight", "reactive"), results["benchmarks"], strict=True):
        mine = [r for r in results["results"] if r["policy"] == policy]
        assert row["policy"] == policy and row["benchmark"] == "two-by-two" and len(row["suites"]) == 2
        for key in ("success_rate", "collision_rate", "spl"):
            assert row[key] == pytest.approx((mine[0][key] + mine[1][key]) / 2)
    printed = capsys.readouterr().out
    assert "two-by-two" in printed.split(clutter)[-1]  # the summary follows the per-suite table


def test_a_map_no_route_crosses_is_refused_not_scored(tmp_path, capsys):
    from sparus_gym.maps import Circle, Goal, Map, Start, save_map

    # A wall of overlapping columns from y = 0 to y = 60 across the route: nothing gets through.
    wall = tuple(Circle(60.0, y, 1.0, 10.0) for y in range(0, 61, 1))
    closed = Map("closed", (120.0, 60.0), 4.0, Start(5.0, 30.0, 0.0), Goal(110.0, 30.0, 2.0), wall)
    path = tmp_path / "closed.yaml"
    save_map(closed, path)
    assert main(["evaluate", "--policy", "straight", "--map", str(path), "--episodes", "1",
                 "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "closed.yaml: no route from start to goal clears the hull" in err and "SPL is undefined" in err
    assert not (tmp_path / "out" / "results.json").exists()


def test_evaluate_cli_rejects_bad_input(tmp_path, capsys):
    assert main(["evaluate", "--policy", "teleport", "--map", "breakwater", "--episodes", "1",
                 "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "unknown policy 'teleport'" in err and "pickle" not in err  # no warning about a file that is not there
    # A training run folder given as the policy: the error says what the run holds, and how to finish it.
    run = tmp_path / "runs" / "ppo-1"
    (run / "checkpoints").mkdir(parents=True)
    (run / "config.yaml").write_text("algo: ppo\n")
    (run / "checkpoints" / "rl_model_64_steps.zip").write_bytes(b"")
    assert main(["evaluate", "--policy", str(run), "--map", "breakwater", "--episodes", "1",
                 "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert f"{run}: a folder, not a model zip" in err and "1 checkpoint in checkpoints/" in err
    assert f"sparus-gym train --resume {run}" in err and "pickle" not in err
    assert main(["evaluate", "--policy", "straight", "--suite", "rocks-eval", "--episodes", "101",
                 "--out", str(tmp_path)]) == 1
    assert "has 100 maps" in capsys.readouterr().err


@pytest.mark.slow  # over 15 s on 2 cores: the CI's slow tier runs it
def test_evaluate_cli_draws_the_figures_and_records_the_episode(tmp_path):
    pytest.importorskip("PIL")
    from PIL import Image

    assert main(["evaluate", "--policy", "dwa", "--map", "breakwater", "--episodes", "1", "--plot", "1",
                 "--record", "--out", str(tmp_path)]) == 0
    for name in ("rates.png", "episode-dwa-breakwater-0.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    with open(tmp_path / "episodes.csv") as f:
        (row,) = list(csv.DictReader(f))
    with Image.open(tmp_path / "episode-dwa-breakwater-0.gif") as gif:
        # One frame every 8 steps, plus the first and the last; half the renderer's size.
        assert gif.n_frames == int(row["steps"]) // 8 + 1 + (int(row["steps"]) % 8 != 0)
        assert gif.size == (640, 360)
    assert row["video"].endswith("episode-dwa-breakwater-0.gif")


def test_validation_curves_get_a_panel_per_suite_and_one_for_all(tmp_path):
    import matplotlib.image

    from sparus_gym.evaluation.plots import plot_validation

    header = "timesteps,time_s,rocks-val_success_rate,rocks-val_collision_rate,columns-val_success_rate,success_rate\n"
    runs = {"a.csv": "0,1,0.2,0.8,0.4,0.3\n500000,60,0.6,0.4,0.8,0.7\n", "b.csv": "0,1,0.1,0.9,0.3,0.2\n"}
    for name, rows in runs.items():
        (tmp_path / name).write_text(header + rows)
    out = tmp_path / "curves.png"
    plot_validation({"a": tmp_path / "a.csv", "b": tmp_path / "b.csv"}, out, {"dwa": {"rocks-val": 0.9, "all": 0.95}})
    height, width = matplotlib.image.imread(out).shape[:2]
    assert (width, height) == (round(3.0 * 3 * 110), round(3.2 * 110))  # rocks-val, columns-val, all


def test_a_traced_episode_keeps_what_the_sonar_detected_on_the_obstacles():
    import gymnasium as gym

    from sparus_gym.evaluation.episodes import Target, make_policy, run_episode

    policy, modes = make_policy("reactive")
    env = gym.make("SparusMSIS-v0", map="breakwater", **modes, navigation={"drift": 0.0})
    result = run_episode(policy, env, "reactive", Target("map", "breakwater"), 0, seed=0, keep_trace=True)
    sensed = np.concatenate(result.trace["sensed"])
    columns = np.array([(o.x, o.y) for o in env.unwrapped.map.obstacles])
    gaps = np.hypot(*(sensed[:, None, :] - columns[None]).transpose(2, 0, 1)).min(axis=1)
    assert len(sensed) > 20 and np.median(gaps) < 1.0  # on the columns (radius 0.6 m), give or take a bin
