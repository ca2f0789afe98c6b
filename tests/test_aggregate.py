"""The seed statistics (sparus_gym.evaluation.aggregate, scripts/seed_scores.py): hand-computed estimates
on small episode tables, their intervals, the refusals of mismatched inputs, the script on a real folder."""

from __future__ import annotations

import csv
import importlib.util
import json
import shutil
import sys
from pathlib import Path

import pytest

from sparus_gym.evaluation.aggregate import aggregate, load_run, markdown_table

ROOT = Path(__file__).resolve().parent.parent
REPS = 400

# Per seed, per suite: (succeeded, path length) of each episode, every shortest path 100 m, so that an
# episode's SPL is 100 / max(path, 100) when it succeeded and 0 otherwise.
SEED_A = {"s": [(True, 100), (True, 125), (False, 90), (True, 200)],  # SPL 1, 0.8, 0, 0.5
          "t": [(True, 100)] * 4}
SEED_B = {"s": [(True, 160), (False, 100), (True, 100), (True, 250)],  # SPL 0.625, 0, 1, 0.4
          "t": [(True, 100), (False, 100), (False, 100), (False, 100)]}


def write_eval(folder: Path, episodes: dict[str, list[tuple[bool, float]]], version: str = "0.13.0.dev0",
               seed: int = 0, env_config: dict | None = None, policies: tuple[str, ...] = ("p",)) -> Path:
    """An evaluate results folder of ``episodes``: results.json and episodes.csv as evaluate writes them."""
    folder.mkdir(parents=True)
    rows = [{"policy": policy, "target": suite, "episode": i, "seed": seed + i, "map_seed": 1000 + i,
             "outcome": "success" if ok else "collision", "path_length": path, "shortest_path": 100.0}
            for policy in policies for suite, eps in episodes.items() for i, (ok, path) in enumerate(eps)]
    with open(folder / "episodes.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    summaries = [{"policy": p, "suite": s, "episodes": len(eps)} for p in policies for s, eps in episodes.items()]
    (folder / "results.json").write_text(json.dumps({
        "version": version, "env_config": env_config or {"sonar": {"range": 50.0}}, "results": summaries,
        "benchmarks": [{"policy": p, "benchmark": "bench", "suites": list(episodes)} for p in policies]}))
    return folder


def two_seeds(tmp_path: Path, copies: int = 1) -> list:
    def repeat(seed: dict) -> dict:
        return {suite: eps * copies for suite, eps in seed.items()}

    return [load_run(write_eval(tmp_path / "a", repeat(SEED_A))), load_run(write_eval(tmp_path / "b", repeat(SEED_B)))]


def width(ci: list[float]) -> float:
    return ci[1] - ci[0]


def test_the_estimates_are_the_hand_computed_ones(tmp_path):
    out = aggregate(two_seeds(tmp_path), "p", reps=REPS)
    s, t = out["suites"]
    assert s["suite"] == "s" and s["episodes"] == 4 and out["seeds"] == 2
    assert s["success_mean"] == pytest.approx(6 / 8)
    assert s["success_by_seed"] == [0.75, 0.75]
    # SPL of the 8 episodes sorted: 0, 0, 0.4, 0.5, 0.625, 0.8, 1, 1; the IQM drops two at each end.
    assert s["spl_iqm"] == pytest.approx((0.4 + 0.5 + 0.625 + 0.8) / 4)
    assert t["success_mean"] == pytest.approx(5 / 8) and t["success_by_seed"] == [1.0, 0.25]
    # Per-(seed, suite) success rates 0.75, 1, 0.75, 0.25: the IQM is 0.75 where their mean is 0.6875.
    b = out["benchmark"]
    assert b["name"] == "bench" and b["suites"] == ["s", "t"]
    assert b["success_iqm"] == pytest.approx(0.75)
    assert out["interval_over"] == "seeds and episodes" and b["interval_over"] == "the seeds within each suite"


def test_the_intervals_hold_the_estimates_and_shrink_with_more_episodes(tmp_path):
    few = aggregate(two_seeds(tmp_path / "few"), "p", reps=REPS)
    many = aggregate(two_seeds(tmp_path / "many", copies=4), "p", reps=REPS)
    for out in (few, many):
        for s in out["suites"]:
            assert s["success_ci95"][0] <= s["success_mean"] <= s["success_ci95"][1]
            assert s["spl_iqm_ci95"][0] <= s["spl_iqm"] <= s["spl_iqm_ci95"][1]
        b = out["benchmark"]
        assert b["success_iqm_ci95"][0] <= b["success_iqm"] <= b["success_iqm_ci95"][1]
    s_few, s_many = few["suites"][0], many["suites"][0]
    assert s_many["success_mean"] == s_few["success_mean"] and s_many["spl_iqm"] == pytest.approx(s_few["spl_iqm"])
    assert 0 < width(s_many["success_ci95"]) < width(s_few["success_ci95"])
    assert 0 < width(s_many["spl_iqm_ci95"]) < width(s_few["spl_iqm_ci95"])


def test_a_seeded_run_is_reproducible(tmp_path):
    runs = two_seeds(tmp_path)
    assert aggregate(runs, "p", reps=REPS, seed=3) == aggregate(runs, "p", reps=REPS, seed=3)


def test_one_seed_gives_intervals_over_the_episodes_and_says_so(tmp_path):
    out = aggregate([load_run(write_eval(tmp_path / "a", SEED_A))], "p", reps=REPS)
    s = out["suites"][0]
    assert out["interval_over"] == "episodes only (one seed)"
    assert "one seed" in out["benchmark"]["interval_over"]
    assert width(s["success_ci95"]) > 0 and width(out["benchmark"]["success_iqm_ci95"]) > 0
    assert "1 seed," in markdown_table([out]) and "episodes only (one seed)" in markdown_table([out])


@pytest.mark.parametrize(("b_kwargs", "b_episodes", "message"), [
    ({"version": "0.12.0"}, SEED_B, "different package versions: 0.13.0.dev0 in"),
    ({"env_config": {"sonar": {"range": 30.0}}}, SEED_B, "different env configs .*: sonar.range"),
    ({}, {"s": SEED_B["s"], "u": SEED_B["t"]}, "different suites: s, t in .*; s, u in"),
    ({}, {"s": SEED_B["s"][:3], "t": SEED_B["t"]}, "different episode counts on s: 4 in .*, 3 in"),
    ({"seed": 100}, SEED_B, "different episodes on s: episode 0 has env seed 0 .* env seed 100"),
])
def test_mismatched_seeds_are_refused_naming_the_difference(tmp_path, b_kwargs, b_episodes, message):
    runs = [load_run(write_eval(tmp_path / "a", SEED_A)), load_run(write_eval(tmp_path / "b", b_episodes, **b_kwargs))]
    with pytest.raises(ValueError, match=message):
        aggregate(runs, "p", reps=REPS)


def test_a_folder_of_several_policies_needs_the_one_to_read(tmp_path):
    folder = write_eval(tmp_path / "a", SEED_A, policies=("p", "q"))
    with pytest.raises(ValueError, match=r"2 policies \(p, q\): give the one to aggregate"):
        load_run(folder)
    assert load_run(folder, "q").policy == "q"
    with pytest.raises(ValueError, match="no episodes of 'r'"):
        load_run(folder, "r")


def test_without_rliable_the_error_names_the_extra(tmp_path, monkeypatch):
    runs = two_seeds(tmp_path)
    monkeypatch.setitem(sys.modules, "rliable", None)
    with pytest.raises(ImportError, match=r'pip install "sparus-gym\[stats\]"'):
        aggregate(runs, "p", reps=REPS)


def test_the_script_on_a_real_folder_given_as_two_seeds(tmp_path, capsys):
    real = ROOT / "docs" / "results" / "ppo-mixed-100-0.13"
    for seed in ("s0", "s1"):
        (tmp_path / seed).mkdir()
        for name in ("results.json", "episodes.csv"):
            shutil.copy(real / name, tmp_path / seed / name)
    spec = importlib.util.spec_from_file_location("seed_scores", ROOT / "scripts" / "seed_scores.py")
    assert spec and spec.loader
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    script.main(["--label", "ppo-mixed", str(tmp_path / "s0"), str(tmp_path / "s1"), "--reps", "200",
                 "--out", str(tmp_path / "out")])
    assert "| columns-eval | ppo-mixed | 2 × 100 | 0.870 [" in capsys.readouterr().out
    written = json.loads((tmp_path / "out" / "seed-scores.json").read_text())["groups"][0]
    expected = {r["suite"]: r["success_rate"] for r in json.loads((real / "results.json").read_text())["results"]}
    assert {s["suite"]: s["success_mean"] for s in written["suites"]} == pytest.approx(expected)
    assert all(s["success_by_seed"] == [expected[s["suite"]]] * 2 for s in written["suites"])
    assert written["benchmark"]["name"] == "benchmark" and written["seeds"] == 2
    assert (tmp_path / "out" / "seed-scores.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "out" / "seed-scores.md").is_file()
