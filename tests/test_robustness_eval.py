"""The robustness evaluation (sparus_gym.evaluation.robustness): the corruption errors' arithmetic, the
grid's validation, level 0 as the plain evaluation, the files written, and --resume.

The episodes run ``straight`` (fast) against itself as the reference, under stand-in presets: what is
tested is the evaluation's machinery, not the presets (their own tests are the conditions').
"""

from __future__ import annotations

import csv
import json
import math
import types

import pytest

from sparus_gym import conditions
from sparus_gym.cli import main
from sparus_gym.evaluation import robustness
from sparus_gym.evaluation.report import Request, run
from sparus_gym.evaluation.robustness import BASE, corruption_errors, curves, number, ratio, scores

#: The stand-in's overlays, small and valid: level l sets one value of its factor's config.
OVERLAYS = {"current": ("current", "speed", lambda level: 0.1 + 0.1 * level),
            "navigation": ("navigation", "drift", lambda level: 0.01 * (1 + level)),
            "sonar": ("sonar", "speckle_looks", lambda level: 4.0 / (1 + level))}


@pytest.fixture
def presets(monkeypatch):
    """A stand-in for ``sparus_gym.conditions`` with its API (FACTORS, LEVELS, preset(factor, level)) and
    overlays of one value each, which the tests can check in the cells' configs."""
    stand_in = types.ModuleType("sparus_gym.conditions")
    stand_in.FACTORS = ("current", "navigation", "sonar")
    stand_in.LEVELS = (0, 1, 2, 3, 4, 5)

    def preset(factor, level):
        section, key, value = OVERLAYS[factor]
        return {} if level == 0 else {section: {key: value(level)}}

    stand_in.preset = preset
    monkeypatch.setattr(robustness, "conditions", stand_in)
    return stand_in


def _grid(out, **change):
    """A small robustness evaluation of ``straight`` on 1 episode of rocks-eval, its own reference."""
    request = {"policies": ["straight"], "suites": ["rocks-eval"], "episodes": 1, "seed": 4, "out": out,
               "conditions": ["current"], "levels": [0, 1], "reference": "straight"} | change
    return json.loads(run(Request(**request)).read_text())


def _rows(path, drop=("decision_ms_median",)):
    with open(path, newline="") as f:
        return [{k: v for k, v in row.items() if k not in drop} for row in csv.DictReader(f)]


def test_corruption_errors_equal_the_hand_computed_ones():
    levels = range(1, 6)
    mine = {(BASE, 0): 0.1} | {("current", lv): e for lv, e in zip(levels, [0.2, 0.4, 0.6, 0.8, 1.0], strict=True)}
    theirs = {(BASE, 0): 0.0} | {("current", lv): e for lv, e in zip(levels, [0.1, 0.2, 0.3, 0.4, 0.5], strict=True)}
    mine |= {("navigation", lv): e for lv, e in zip(levels, [0, 0, 0, 0, 0.5], strict=True)}
    theirs |= {("navigation", lv): e for lv, e in zip(levels, [0, 0, 0, 0.25, 0.25], strict=True)}
    mine |= {("sonar", lv): 0.1 for lv in levels}
    theirs |= {("sonar", lv): 0.2 for lv in levels}
    got = corruption_errors(mine, theirs, ["current", "navigation", "sonar"])
    # CE: 3.0 / 1.5, 0.5 / 0.5, 0.5 / 1.0; relative: (3.0 - 5 x 0.1) / 1.5, (0.5 - 0.5) / 0.5, (0.5 - 0.5) / 1.0.
    assert got["ce"] == pytest.approx({"current": 2.0, "navigation": 1.0, "sonar": 0.5})
    assert got["mce"] == pytest.approx(3.5 / 3)
    assert got["relative_ce"] == pytest.approx({"current": 2.5 / 1.5, "navigation": 0.0, "sonar": 0.0})
    assert got["relative_mce"] == pytest.approx(2.5 / 1.5 / 3)
    assert got["levels"] == {f: [1, 2, 3, 4, 5] for f in ("current", "navigation", "sonar")}
    # The reference against itself is 1 by construction.
    assert corruption_errors(theirs, theirs, ["current", "sonar"])["mce"] == 1.0


def test_a_reference_that_never_fails_gives_inf_or_undefined_not_zero():
    assert ratio(0.3, 0.0) == math.inf
    assert math.isnan(ratio(0.0, 0.0)) and math.isnan(ratio(0.2, -0.1))
    assert math.isnan(ratio(0.1 + 0.2 - 0.3, 0.0))  # float dust is 0, not a failure
    mine = {(BASE, 0): 0.0, ("current", 2): 0.5, ("sonar", 2): 0.0}
    theirs = {(BASE, 0): 0.0, ("current", 2): 0.0, ("sonar", 2): 0.0}
    got = corruption_errors(mine, theirs, ["current", "sonar"])
    assert got["ce"]["current"] == math.inf and math.isnan(got["ce"]["sonar"])
    assert math.isnan(got["mce"])  # one factor undefined leaves the mean undefined, not the other's value
    assert corruption_errors(mine, theirs, ["current"])["mce"] == math.inf
    # Without level 0 there is no relative CE; without severity levels, no CE.
    assert math.isnan(corruption_errors({("current", 1): 0.5}, {("current", 1): 0.5}, ["current"])["relative_mce"])
    assert math.isnan(corruption_errors({(BASE, 0): 0.1}, {(BASE, 0): 0.1}, ["current"])["mce"])
    assert [number(x) for x in (0.5, math.inf, math.nan)] == [0.5, "inf", "undefined"]


def test_curves_average_the_targets_and_skip_a_cell_a_target_lacks():
    rows = [{"policy": "p", "suite": s, "factor": "sonar", "level": 3, "success_rate": r, "collision_rate": c}
            for s, r, c in (("a", 0.8, 0.1), ("b", 0.4, 0.5))]
    rows.append({"policy": "p", "suite": "a", "factor": "sonar", "level": 4, "success_rate": 0.1,
                 "collision_rate": 0.9})
    (point,) = curves(rows, ["a", "b"])
    assert (point["level"], point["success_rate"], point["collision_rate"]) == (3, pytest.approx(0.6), 0.3)
    assert point["failure_rate"] == pytest.approx(0.4)
    (score,) = scores([point], ["sonar"], "p")
    assert score["ce"] == {"sonar": 1.0}


@pytest.mark.parametrize(("options", "message"), [
    (["--conditions", "reefs"], "unknown condition factor 'reefs': the factors are current, navigation, sonar, or all"),
    (["--conditions", "sonar", "--levels", "0,7"], "unknown severity level 7: the levels are 0, 1, 2, 3, 4, 5"),
    (["--levels", "1"], "--levels and --resume belong to the robustness evaluation"),
    (["--resume"], "--levels and --resume belong to the robustness evaluation"),
    (["--conditions", "all", "--plot", "1"], "--plot, --record and --compare draw single episodes"),
])
def test_a_bad_grid_is_an_error_naming_the_valid_values_before_anything_runs(presets, options, message, tmp_path,
                                                                             capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["evaluate", "--policy", "straight", "--suite", "rocks-eval", *options]) == 1
    assert message in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("options", [["--levels", "one"], ["--resume", "--overwrite"]])
def test_a_malformed_grid_option_is_a_usage_error(options, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as usage:
        main(["evaluate", "--policy", "straight", "--suite", "robustness", *options])
    assert usage.value.code == 2
    assert not list(tmp_path.iterdir())


def test_the_suite_robustness_is_every_factor_and_level_on_the_benchmarks_suites(presets, monkeypatch):
    asked = []
    monkeypatch.setattr(robustness, "run", asked.append)  # what the grid would run, without running it
    run(Request(policies=["straight"], suites=["robustness"]))
    (r,) = asked
    cells = [(c.factor, c.level) for c in robustness.grid(r.conditions or ["all"], r.levels)]
    assert cells == [(BASE, 0)] + [(f, lv) for f in presets.FACTORS for lv in range(1, 6)]
    assert [t.name for t in robustness.robustness_targets(r.suites, r.maps)] == [
        "rocks-eval", "columns-eval", "traps-eval", "currents-eval", "clutter-eval", "decoys-eval"]


def test_level_0_is_the_plain_evaluation(presets, tmp_path):
    plain = run(Request(policies=["straight"], suites=["rocks-eval"], episodes=2, seed=3, out=tmp_path / "plain"))
    grid = _grid(tmp_path / "grid", episodes=2, seed=3, levels=[0])
    rows = _rows(tmp_path / "grid" / "episodes.csv", drop=("decision_ms_median", "factor", "level"))
    assert rows == _rows(tmp_path / "plain" / "episodes.csv") and len(rows) == 2
    # straight ignores the sonar, so its episodes alone would not show a sonar overlay: the configs must match.
    assert grid["robustness"]["cells"][0]["env_config"] == json.loads(plain.read_text())["env_config"]
    (theirs,) = json.loads(plain.read_text())["results"]
    (mine,) = grid["results"]
    assert (mine["factor"], mine["level"]) == (BASE, 0)
    timed = ("factor", "level", "decision_ms_median")
    assert {k: v for k, v in mine.items() if k not in timed} == {k: v for k, v in theirs.items() if k not in timed}


def test_the_grid_writes_its_files_with_each_cells_config(presets, tmp_path, capsys):
    out = tmp_path / "out"
    done = _grid(out, conditions=["current", "sonar"], levels=[0, 2], env_config={"sonar": {"range": 40.0}})
    assert {p.name for p in out.iterdir()} == {"results.json", "episodes.csv", "env-config.yaml", "robustness.png"}
    assert sorted(done["files"]) == ["env-config.yaml", "episodes.csv", "robustness.png"] and done["complete"]
    cells = {(c["factor"], c["level"]): c for c in done["robustness"]["cells"]}
    assert list(cells) == [(BASE, 0), ("current", 2), ("sonar", 2)]
    # The preset goes on top of --env-config: both show in the cell's resolved config.
    assert cells["current", 2]["conditions"] == {"current": {"speed": pytest.approx(0.3)}}
    assert cells["current", 2]["env_config"]["current"]["speed"] == pytest.approx(0.3)
    assert cells["sonar", 2]["env_config"]["sonar"]["speckle_looks"] == pytest.approx(4.0 / 3)
    assert all(c["env_config"]["sonar"]["range"] == 40.0 for c in cells.values())
    rows = _rows(out / "episodes.csv")
    assert [(r["factor"], r["level"]) for r in rows] == [(BASE, "0"), ("current", "2"), ("sonar", "2")]
    (score,) = done["robustness"]["scores"]
    assert score["reference"] == "straight" and score["levels"] == {"current": [2], "sonar": [2]}
    assert {p["level"] for p in done["robustness"]["curves"]} == {0, 2}
    assert (out / "robustness.png").stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "corruption errors against straight" in printed and "CE current" in printed
    # A robustness folder is refused as any evaluate's, naming --resume too; --overwrite replaces it.
    with pytest.raises(ValueError, match="give --resume to go on from its cells, --overwrite"):
        _grid(out)
    assert len(_grid(out, overwrite=True)["results"]) == 2


def test_resume_goes_on_after_a_stop_and_adds_cells_without_rerunning_any(presets, tmp_path, monkeypatch, capsys):
    from sparus_gym.evaluation import episodes

    whole = tmp_path / "whole"
    _grid(whole, conditions=["current", "sonar"])
    real = episodes.run_jobs

    def stopped_after(n):
        def run_jobs(*args, **kwargs):
            results = real(*args, **kwargs)
            for _ in range(n):
                yield next(results)
            raise KeyboardInterrupt

        return run_jobs

    out = tmp_path / "out"
    monkeypatch.setattr(episodes, "run_jobs", stopped_after(0))
    with pytest.raises(KeyboardInterrupt):
        _grid(out)
    assert "holds the 0 (policy, target, cell) done; --resume goes on from them" in capsys.readouterr().err
    assert json.loads((out / "results.json").read_text())["files"] == ["env-config.yaml"]
    monkeypatch.setattr(episodes, "run_jobs", stopped_after(1))
    with pytest.raises(KeyboardInterrupt):
        _grid(out, resume=True)
    partial = json.loads((out / "results.json").read_text())
    assert not partial["complete"] and len(partial["results"]) == 1
    monkeypatch.setattr(episodes, "run_jobs", real)
    _grid(out, resume=True)  # the cell current-1
    assert "1 of 2 (policy, target, cell) to run" in capsys.readouterr().out
    resumed = _grid(out, conditions=["sonar"], resume=True)  # adds sonar-1: level 0 and current-1 are kept
    assert "1 of 3 (policy, target, cell) to run" in capsys.readouterr().out
    assert resumed["complete"] and [c["factor"] for c in resumed["robustness"]["cells"]] == [BASE, "current", "sonar"]
    assert _rows(out / "episodes.csv") == _rows(whole / "episodes.csv")
    with pytest.raises(ValueError, match=r"was run otherwise \(seed 4 there, 5 here\)"):
        _grid(out, seed=5, resume=True)
    plain = tmp_path / "plain"
    run(Request(policies=["straight"], suites=["rocks-eval"], episodes=1, out=plain))
    with pytest.raises(ValueError, match="holds a plain evaluate, not a robustness evaluation"):
        _grid(plain, resume=True)


def test_a_missing_reference_runs_too(presets, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(robustness, "_report", lambda out, doc, cells, summaries, rows: summaries)
    done = robustness.run(Request(policies=["straight"], suites=["rocks-eval"], episodes=1, out=tmp_path,
                                  conditions=["sonar"], levels=[0], reference="reactive"))
    assert "reactive runs too: it is the reference of the corruption errors" in capsys.readouterr().out
    assert [s["policy"] for s in done] == ["straight", "reactive"]


def test_the_shipped_presets_make_the_full_grid():
    from sparus_gym.config import make_config

    cells = robustness.grid(["all"])
    assert [(c.factor, c.level) for c in cells] == [(BASE, 0)] + [(f, lv) for f in conditions.FACTORS
                                                                  for lv in range(1, 6)]
    assert all(list(c.conditions) == [c.factor] for c in cells[1:])
    for cell in cells:
        make_config(cell.conditions)


@pytest.mark.slow  # a local Ray's start takes most of its 20 s and more on 2 cores: the CI's slow tier runs it
@pytest.mark.xdist_group("ray")  # one local Ray at a time, with tests/test_ray.py's
def test_the_ray_backend_gives_the_local_grid(presets, tmp_path):
    ray = pytest.importorskip("ray", reason="Ray is not installed (it comes with the test extra)")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        _grid(tmp_path / "ray", conditions=["navigation"], backend="ray")
    finally:
        ray.shutdown()
    _grid(tmp_path / "local", conditions=["navigation"], workers=2)
    assert _rows(tmp_path / "ray" / "episodes.csv") == _rows(tmp_path / "local" / "episodes.csv")


def test_the_shipped_presets_run_through_the_grid(tmp_path):
    done = _grid(tmp_path, conditions=["all"], levels=[1, 5])  # the mildest and the harshest, to keep it short
    assert len(done["results"]) == 6 and done["complete"]
    cells = {(c["factor"], c["level"]): c for c in done["robustness"]["cells"]}
    for factor in conditions.FACTORS:
        assert cells[factor, 5]["conditions"] == conditions.preset(factor, 5)
    assert {(p["factor"], p["level"]) for p in done["robustness"]["curves"]} == set(cells)
