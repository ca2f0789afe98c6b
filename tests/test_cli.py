"""The command line's own contract: help, version, listing, ``python -m``."""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest
from sparus_gym.agents import agent_names
from sparus_gym.baselines import BASELINES

from sparus_gym import __version__
from sparus_gym.cli import build_parser, main
from sparus_gym.config import OBS_MODES
from sparus_gym.resources import shipped_names


def _helps() -> list[str]:
    parser = build_parser()
    subparsers = next(a for a in parser._actions if a.dest == "command").choices
    return [parser.format_help(), *(p.format_help() for p in subparsers.values())]


def test_help_is_plain_text_and_names_every_subcommand_and_the_exit_codes():
    top, *subcommands = _helps()
    for command in ("evaluate", "train", "tune", "list"):
        assert command in top
    assert "130 interrupted" in top and "1 an error" in top and "2 a usage error" in top
    for text in (top, *subcommands):
        assert not re.search(r"``|:class:|:func:|:data:", text), text


def test_python_dash_m_prints_the_version():
    out = subprocess.run([sys.executable, "-m", "sparus_gym", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"sparus-gym {__version__}"


def test_list_names_every_shipped_item(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    names = [*BASELINES, *agent_names(), *(n for kind in ("maps", "suites", "env", "ppo", "tune")
                                           for n in shipped_names(kind))]
    listed = {line.split()[0] for line in out.splitlines() if line.startswith("  ")}
    assert set(names) <= listed
    # Agents come with their headline scores from their model cards.
    assert re.search(r"ppo-mixed .* success .*rocks-eval \d\.\d+", out)
    assert main(["list", "suites"]) == 0
    assert "rocks-eval" in capsys.readouterr().out


def test_list_refuses_an_unknown_kind(capsys):
    assert main(["list", "reefs"]) == 1
    assert "nothing of kind 'reefs' ships; kinds: baselines" in capsys.readouterr().err


@pytest.mark.parametrize("flag", ["--help", "--version"])
def test_help_and_version_exit_zero(flag, capsys):
    with pytest.raises(SystemExit) as done:
        main([flag])
    assert done.value.code == 0


def test_show_draws_a_map_with_a_sweep_and_a_suites_first_maps(tmp_path, capsys):
    assert main(["show", "breakwater", "--sonar", "--out", str(tmp_path / "bw.png")]) == 0
    assert (tmp_path / "bw.png").stat().st_size > 20_000
    assert main(["show", "traps-val", "--maps", "2", "--out", str(tmp_path / "traps.png")]) == 0
    assert sorted(p.name for p in tmp_path.glob("traps-*.png")) == ["traps-0.png", "traps-1.png"]


def test_show_prints_what_is_wrong_with_a_malformed_map(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nsize: [10, 10]\n")
    assert main(["show", str(bad)]) == 1
    assert f"{bad}: missing keys 'altitude', 'start', 'goal'" in capsys.readouterr().err
    assert not list(tmp_path.glob("*.png"))


def test_one_sweep_sees_the_columns_in_range(tmp_path):
    from sparus_gym.envs.sparus_msis import SparusMSISEnv
    from sparus_gym.evaluation.show import one_sweep

    env = SparusMSISEnv(obs_mode="dict", map="breakwater", navigation={"drift": 0.0}, current={"speed": 0.0},
                        sonar={"range": 60.0})
    env.reset(seed=0)
    sweep = one_sweep(env)
    columns = np.array([(o.x, o.y) for o in env.map.obstacles if o.x == 60.0])
    # Every detection lies on a column of the first row, the one the beams reach, within a few bins.
    gaps = np.hypot(*(sweep["detections"][:, None, :] - columns[None]).transpose(2, 0, 1)).min(axis=1)
    assert len(gaps) > 0 and gaps.max() < 0.6 + 3 * 60.0 / env.config.sonar.bins
    # The beams fan over the sector ahead: bearings within the ±59 degrees of the head positions.
    assert np.abs(sweep["beams"][:, 2]).max() <= np.radians(60)


def test_an_unknown_env_keyword_is_a_type_error_as_well_as_a_config_error():
    import gymnasium as gym

    from sparus_gym.config import ConfigError

    # TorchRL's GymEnv probes gym.make(..., frameskip=...) and expects a TypeError when it is not taken.
    with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip': unknown config key") as error:
        gym.make("SparusMSIS-v0", frameskip=4)
    assert isinstance(error.value, ConfigError)
    with pytest.raises(TypeError, match=r"sonar: unknown config key 'rnage' \(valid"):
        gym.make("SparusMSIS-v0", sonar={"rnage": 30})


def test_config_takes_a_shipped_env_config_name_or_a_yaml_path(tmp_path):
    import gymnasium as gym

    env = gym.make("SparusMSIS-v0", config="thesis")
    assert env.unwrapped.config.sonar.intensity_model == "thesis"
    (tmp_path / "mine.yaml").write_text("sonar: {range: 30.0}\n")
    env = gym.make("SparusMSIS-v0", config=str(tmp_path / "mine.yaml"), current={"speed": 0.2})
    assert env.unwrapped.config.sonar.range == 30.0 and env.unwrapped.config.current.speed == 0.2


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_train_takes_eval_overrides_and_warns_when_it_would_never_validate(tmp_path, capsys):
    import yaml

    config = {"algo": "ppo", "n_envs": 2, "vec_env": "batched", "total_timesteps": 128, "policy": "MlpPolicy",
              "hyperparams": {"n_steps": 64, "batch_size": 64, "n_epochs": 1, "policy_kwargs": {"net_arch": [8]}},
              "eval": {"suites": ["rocks-val"], "episodes": 1, "freq": 1000}, "env_kwargs": {"map": "rocks"}}
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(config))
    args = ["train", "--config", str(tmp_path / "c.yaml"), "--out", str(tmp_path)]
    assert main([*args, "--name", "quiet"]) == 0
    assert "fewer than eval.freq (1000): the run will not validate" in capsys.readouterr().err
    assert not (tmp_path / "quiet" / "evaluations.csv").exists()
    assert main([*args, "--name", "validated", "--eval", "freq=64", "episodes=1"]) == 0
    assert "will not validate" not in capsys.readouterr().err
    assert (tmp_path / "validated" / "evaluations.csv").is_file()
    assert yaml.safe_load((tmp_path / "validated" / "config.yaml").read_text())["eval"]["freq"] == 64


def test_a_suite_of_map_files_evaluates_each_map_in_turn(tmp_path, capsys):
    import csv
    import shutil

    from sparus_gym.maps import MapError, load_suite
    from sparus_gym.resources import shipped_file

    for name in ("breakwater", "stone-field"):
        shutil.copyfile(str(shipped_file("maps", name)), tmp_path / f"{name}.yaml")
    (tmp_path / "harbour.yaml").write_text("name: harbour\nmaps: [breakwater.yaml, stone-field.yaml]\n")
    suite = load_suite(tmp_path / "harbour.yaml")
    assert len(suite) == 2 and [m.name for m in suite.maps()] == ["breakwater", "stone-field"]
    out = tmp_path / "out"
    assert main(["evaluate", "--policy", "straight", "--suite", str(tmp_path / "harbour.yaml"), "--episodes", "2",
                 "--out", str(out)]) == 0
    with open(out / "episodes.csv") as f:
        assert [r["map_name"] for r in csv.DictReader(f)] == ["breakwater", "stone-field"]
    assert main(["evaluate", "--policy", "straight", "--suite", str(tmp_path / "harbour.yaml"), "--episodes", "3",
                 "--out", str(out), "--overwrite"]) == 1
    assert "has 2 maps; episode 2 asked for" in capsys.readouterr().err
    (tmp_path / "bad.yaml").write_text("name: bad\nmaps: [breakwater.yaml, nowhere.yaml]\n")
    with pytest.raises(MapError, match=r"nowhere\.yaml"):
        load_suite(tmp_path / "bad.yaml")


@pytest.mark.slow  # over 15 s on 2 cores: the CI's slow tier runs it
def test_compare_draws_the_policies_of_one_episode_on_one_map(tmp_path, capsys):
    args = ["evaluate", "--policy", "reactive", "--policy", "straight", "--map", "breakwater", "--episodes", "1"]
    assert main([*args, "--compare", "--out", str(tmp_path)]) == 1
    assert "--compare draws the episodes --plot N traces" in capsys.readouterr().err
    assert main([*args, "--plot", "1", "--record", "--compare", "--out", str(tmp_path)]) == 0
    header = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("policy"))
    assert all(f"{o}_rate" in header for o in ("success", "collision", "out_of_bounds", "timeout", "aborted"))
    assert (tmp_path / "compare-breakwater-0.png").stat().st_size > 20_000
    from PIL import Image

    with Image.open(tmp_path / "compare-breakwater-0.gif") as both, \
            Image.open(tmp_path / "episode-reactive-breakwater-0.gif") as one, \
            Image.open(tmp_path / "episode-straight-breakwater-0.gif") as other:
        assert both.size == (one.width + other.width, one.height)
        assert both.n_frames == max(one.n_frames, other.n_frames)


@pytest.mark.parametrize("obs_mode", OBS_MODES)
def test_torchrl_makes_the_env_by_id(obs_mode):
    torchrl = pytest.importorskip("torchrl", reason="TorchRL is not installed (it comes with the test extra)")
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv("SparusMSIS-v0", obs_mode=obs_mode)  # probes frameskip=, which the env refuses as a TypeError
    check_env_specs(env)
    rollout = env.rollout(4)
    assert rollout.batch_size == (4,) and torchrl is not None


def test_a_usage_error_exits_2_and_an_error_1(capsys):
    with pytest.raises(SystemExit) as usage:
        main(["evaluate", "--episodes", "3"])  # --policy missing
    assert usage.value.code == 2
    assert main(["evaluate", "--policy", "nope", "--map", "breakwater", "--episodes", "1"]) == 1
    err = capsys.readouterr().err
    assert "unknown policy 'nope'" in err and "pickle" not in err


def _walled_map(tmp_path, gap: float) -> str:
    """A 40 x 20 m map crossed by a wall at x = 20 with an opening of ``gap`` m at its top."""
    wall = [[19.5, 0.0], [20.5, 0.0], [20.5, 20.0 - gap], [19.5, 20.0 - gap]]
    file = tmp_path / f"wall-{gap:g}.yaml"
    file.write_text(f"name: wall\nsize: [40, 20]\naltitude: 3\nstart: {{x: 5, y: 10, heading: 0}}\n"
                    f"goal: {{x: 35, y: 10, radius: 1}}\nobstacles:\n"
                    f"  - {{shape: polygon, points: {wall}, height: 10}}\n")
    return str(file)


def test_show_refuses_more_maps_than_the_suite_has_before_writing_any(tmp_path, capsys):
    import shutil

    from sparus_gym.resources import shipped_file

    for name in ("breakwater", "stone-field"):
        shutil.copyfile(str(shipped_file("maps", name)), tmp_path / f"{name}.yaml")
    (tmp_path / "harbour.yaml").write_text("name: harbour\nmaps: [breakwater.yaml, stone-field.yaml]\n")
    assert main(["show", str(tmp_path / "harbour.yaml"), "--maps", "3", "--out", str(tmp_path / "h.png")]) == 1
    assert "harbour has 2 maps; --maps 3 asks for more" in capsys.readouterr().err
    assert not list(tmp_path.glob("*.png"))


def test_show_prints_the_verdict_and_exits_1_on_a_map_the_hull_cannot_cross(tmp_path, capsys):
    import warnings

    from sparus_gym.config import VehicleConfig

    hull = VehicleConfig().hull_radius
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # matplotlib's "No artists with labels found" among them
        assert main(["show", _walled_map(tmp_path, 0.0), "--out", str(tmp_path / "closed.png")]) == 1
        out = capsys.readouterr().out
        assert f"NOT feasible: no route from start to goal clears the hull (radius {hull:g} m)" in out
        assert (tmp_path / "closed.png").is_file()  # the picture still shows why
        assert main(["show", _walled_map(tmp_path, 6.0), "--out", str(tmp_path / "open.png")]) == 0
    length = float(re.search(r"feasible: shortest path (\d+(\.\d+)?) m", capsys.readouterr().out).group(1))
    # Over the wall's top corner into the goal's circle: at least 2 x hypot(15, 4) - 1 = 30.05 m, and
    # up to 8 % more on the 8-connected grid.
    assert 30.05 < length < 1.09 * 31.05


_EVALUATE = ["evaluate", "--policy", "straight", "--map", "breakwater", "--episodes", "1"]


@pytest.mark.parametrize(("argv", "option"), [
    ([*_EVALUATE, "--workers", "0"], "--workers"),
    ([*_EVALUATE, "--plot", "-1"], "--plot"),
    ([*_EVALUATE, "--record", "0"], "--record"),
    ([*_EVALUATE[:-1], "0"], "--episodes"),
    ([*_EVALUATE, "--seed", "-1"], "--seed"),
    ([*_EVALUATE, "--workers", "1.5"], "--workers"),
    (["show", "traps-val", "--maps", "0"], "--maps"),
    (["train", "--config", "rocks", "--n-envs", "0"], "--n-envs"),
    (["train", "--config", "rocks", "--total-timesteps", "0"], "--total-timesteps"),
    (["train", "--config", "rocks", "--seed", "-3"], "--seed"),
])
def test_a_count_out_of_range_is_a_usage_error_naming_the_option(argv, option, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as usage:
        main(argv)
    assert usage.value.code == 2
    assert f"argument {option}" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # nothing ran, nothing was written


def test_evaluate_without_a_suite_or_map_is_a_usage_error(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as usage:
        main(["evaluate", "--policy", "straight", "--episodes", "1"])
    assert usage.value.code == 2
    assert "give at least one --suite or --map" in capsys.readouterr().err


def test_evaluate_refuses_an_earlier_runs_folder_and_overwrite_removes_exactly_its_files(tmp_path, capsys):
    import json

    out = tmp_path / "results"
    first = ["evaluate", "--policy", "reactive", "--policy", "straight", "--map", "breakwater", "--episodes", "1",
             "--plot", "1", "--compare", "--out", str(out)]
    assert main(first) == 0
    written = {p.name for p in out.iterdir()}
    assert {"compare-breakwater-0.png", "episode-reactive-breakwater-0.png", "rates.png"} <= written
    assert set(json.loads((out / "results.json").read_text())["files"]) == written - {"results.json"}
    (out / "notes.txt").write_text("mine")
    capsys.readouterr()
    again = ["evaluate", "--policy", "straight", "--map", "stone-field", "--episodes", "1", "--out", str(out)]
    assert main(again) == 1
    err = capsys.readouterr().err
    assert f"{out} holds the files of an earlier evaluate" in err and "--overwrite" in err
    assert {p.name for p in out.iterdir()} == written | {"notes.txt"}  # refused before anything ran
    assert main([*again, "--overwrite"]) == 0
    results = json.loads((out / "results.json").read_text())
    assert [r["policy"] for r in results["results"]] == ["straight"]
    # The earlier run's figures are gone; the user's own file stays.
    assert {p.name for p in out.iterdir()} == {"results.json", "episodes.csv", "env-config.yaml", "rates.png",
                                                "notes.txt"}
    # A folder with other files but no earlier results is used as it is.
    (tmp_path / "mixed").mkdir()
    (tmp_path / "mixed" / "data.csv").write_text("x\n")
    assert main([*again[:-1], str(tmp_path / "mixed")]) == 0


def test_building_the_parser_imports_nothing_heavy():
    # --help and --version must answer at once: no numpy, scipy, numba, torch or gymnasium behind them.
    code = ("import sys, sparus_gym.cli as cli; cli.build_parser(); "
            "print(' '.join(m for m in ('numpy', 'scipy', 'numba', 'torch', 'gymnasium', 'matplotlib', 'yaml') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == []
    help_text = subprocess.run([sys.executable, "-m", "sparus_gym", "--help"], capture_output=True, text=True,
                               check=True).stdout
    assert "evaluate" in help_text and "exit status" in help_text


def test_the_parsers_choices_are_the_packages():
    from sparus_gym import cli
    from sparus_gym.evaluation.episodes import BACKENDS
    from sparus_gym.evaluation.listing import KINDS

    assert cli.BASELINE_NAMES == tuple(BASELINES)
    assert cli.BACKEND_NAMES == BACKENDS
    assert cli.OBS_MODE_NAMES == OBS_MODES
    assert cli.LIST_KINDS == tuple(KINDS)


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_importing_the_package_registers_the_env_and_checks_the_kernel_cache_whatever_comes_first():
    # Both wait for the import of gymnasium and numba, so that the package's own import costs neither.
    check = ("import sys, sparus_gym, sparus_gym.jit as jit; calls = []; "
             "jit.drop_stale_kernels = lambda: calls.append(1); "
             "assert 'numba' not in sys.modules and not calls; import numba; assert calls == [1], calls")
    first = ("import numba, sys, types; calls = []; jit = types.ModuleType('sparus_gym.jit'); "
             "jit.drop_stale_kernels = lambda: calls.append(1); sys.modules['sparus_gym.jit'] = jit; "
             "import sparus_gym; assert calls == [1], calls")
    for code in (check, first,
                 "import sparus_gym, gymnasium as gym; gym.make('SparusMSIS-v0')",
                 "import gymnasium as gym, sparus_gym; gym.make('SparusMSIS-v0')",
                 "import sparus_gym; from gymnasium.envs.registration import registry; "
                 "assert 'SparusMSIS-v0' in registry",
                 "import gymnasium as gym; gym.make('sparus_gym:SparusMSIS-v0')"):
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
