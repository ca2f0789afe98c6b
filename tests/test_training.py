"""Training configs, the train/resume/evaluate path, model loading and the shipped agents' checksums."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from sparus_gym.agents import AgentChecksumError, agent_env_kwargs, agent_files, agent_names, sha256
from stable_baselines3.common.callbacks import BaseCallback

from configs import tiny_training
from sparus_gym.cli import main
from sparus_gym.evaluation.models import ModelError, algo_class, load_policy, obs_mode_of, vecnormalize_path
from sparus_gym.resources import shipped_names
from sparus_gym.training.config import TrainingError, load_train_config, parse_assignments, parse_value
from sparus_gym.training.run import _hyperparams, resume, train

TINY = tiny_training(
    n_envs=1, vec_env="dummy", total_timesteps=512, env_kwargs={"map": "columns"},
    hyperparams={"n_steps": 128, "batch_size": 64, "n_epochs": 1, "policy_kwargs": {"net_arch": [16]}},
    eval={"suites": ["columns-val"], "episodes": 1, "freq": 256},
)


def write(tmp_path: Path, data: dict, name: str = "tiny.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_values_are_parsed_as_data_and_numeric_strings_become_numbers():
    assert parse_value("2e6") == 2_000_000 and isinstance(parse_value("2e6"), int)
    assert parse_value("3e-4") == pytest.approx(3e-4)
    assert parse_value("[64, 64]") == [64, 64]
    assert parse_value("true") is True
    assert parse_value("rocks") == "rocks"
    assert parse_value("__import__('os')") == "__import__('os')"  # a string, never evaluated
    parsed = parse_assignments(["sonar.range=30", "map=rocks"], "--env-kwargs")
    assert parsed == {"sonar": {"range": 30}, "map": "rocks"}
    with pytest.raises(TrainingError, match="key=value"):
        parse_assignments(["learning_rate"], "--hyperparams")


def test_overrides_apply_file_then_kwargs_then_flags(tmp_path):
    data = {**TINY, "total_timesteps": "2e6", "hyperparams": {**TINY["hyperparams"], "learning_rate": "3e-4"},
            "env_kwargs": {"map": "rocks", "sonar": {"range": 40.0, "bins": 80}}}
    cfg = load_train_config(write(tmp_path, data))
    assert cfg.total_timesteps == 2_000_000 and cfg.hyperparams["learning_rate"] == pytest.approx(3e-4)
    cfg = load_train_config(
        write(tmp_path, data),
        env_kwargs={"sonar": {"range": 30}},
        hyperparams={"learning_rate": 1e-4},
        total_timesteps="5e4",
        seed=3,
    )
    assert cfg.hyperparams["learning_rate"] == 1e-4 and cfg.hyperparams["n_steps"] == 128
    assert cfg.env_kwargs == {"map": "rocks", "sonar": {"range": 30, "bins": 80}}  # merged, not replaced
    assert cfg.total_timesteps == 50_000 and cfg.seed == 3


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"learning_rat": 1e-3}, "unknown key 'learning_rat'"),
        ({"hyperparams": {"n_step": 64}}, "unknown ppo hyperparameter 'n_step'"),
        ({"eval": {"suite": ["rocks-val"]}}, "unknown eval key 'suite'"),
        ({"algo": "a2c"}, "algo must be one of"),
        ({"total_timesteps": -5}, "total_timesteps must be a positive integer"),
        ({"normalize": "yes"}, "normalize must be"),
        ({"vec_env": "async"}, "vec_env must be one of batched, subproc, dummy"),
        ({"vec_env": "batched", "workers": 2}, r"workers must be an integer from 1 to n_envs \(1\)"),
        ({"vec_env": "subproc", "n_envs": 2, "workers": 2}, "workers applies to vec_env: batched"),
        ({"vec_env": "batched", "env_id": "CartPole-v1"}, "batched runs SparusMSIS-v0 only"),
    ],
)
def test_bad_configs_fail_with_the_key_named(tmp_path, change, message):
    with pytest.raises(TrainingError, match=message):
        load_train_config(write(tmp_path, {**TINY, **change}))


@pytest.mark.parametrize("name", shipped_names("ppo"))
def test_every_shipped_training_config_makes_a_model_that_acts_on_its_env(name):
    # Loading validates the file; what is left to go wrong is a policy that cannot read the env's
    # observations (an MlpPolicy on a dict mode) or hyperparameters the algorithm refuses.
    cfg = load_train_config(name)
    env = gym.make(cfg.env_id, **cfg.env_kwargs)
    model = algo_class(cfg.algo)(cfg.policy, env, device="cpu", **_hyperparams(cfg))
    assert model.observation_space == env.observation_space
    # Evaluation builds a model's env from the mode its observation space names.
    assert obs_mode_of(model.observation_space) == env.unwrapped.config.obs_mode
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action.astype(np.float32))


class InterruptAt(BaseCallback):
    """Acts as a Ctrl-C once training has reached ``steps``."""

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = steps

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.steps:
            raise KeyboardInterrupt
        return True


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
@pytest.mark.parametrize("vec_env", ["dummy", "batched"])
def test_train_interrupt_resume_and_evaluate(tmp_path, vec_env):
    # The batched run trains on weighted random maps with the geodesic progress reward; its validation
    # episodes take the suites' maps and keep the reward.
    batched_env = {"map_weights": {"columns": 3, "rocks": 0}, "reward": {"progress_metric": "geodesic"}}
    data = TINY if vec_env == "dummy" else {**TINY, "vec_env": "batched", "n_envs": 2, "env_kwargs": batched_env,
                                             "hyperparams": {**TINY["hyperparams"], "n_steps": 64}}
    cfg = load_train_config(write(tmp_path, data))
    run = tmp_path / "run"
    assert train(cfg, run, extra_callbacks=[InterruptAt(300)]) == 130
    checkpoint = run / "checkpoints" / "rl_model_300_steps.zip"
    assert checkpoint.is_file() and vecnormalize_path(checkpoint).is_file()
    assert not (run / "final_model.zip").exists()
    assert resume(run) == 0
    final = load_policy(run / "final_model.zip")
    assert final.model.num_timesteps >= 512  # same step count: 300 before the interrupt, the rest after
    assert final.normalizer is not None and not final.normalizer.training
    with open(run / "evaluations.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["timesteps"]) for r in rows][:1] == [256] and "columns-val_success_rate" in rows[0]
    summary = json.loads((run / "summary.json").read_text())
    assert [s["interrupted"] for s in summary["sessions"]] == [True, False]
    assert yaml.safe_load((run / "config.yaml").read_text())["total_timesteps"] == 512
    with pytest.raises(TrainingError, match="complete"):
        resume(run)
    out = tmp_path / "eval"
    assert main(["evaluate", "--policy", str(run / "best_model.zip"), "--map", "breakwater", "--episodes", "1",
                 "--out", str(out)]) == 0
    result = json.loads((out / "results.json").read_text())["results"][0]
    assert result["episodes"] == 1 and result["policy"].endswith("best_model.zip")


def test_cli_train_refuses_an_existing_run_and_bad_overrides(tmp_path, capsys):
    config = write(tmp_path, TINY)
    (tmp_path / "runs" / "ppo-tiny-0").mkdir(parents=True)
    assert main(["train", "--config", str(config), "--out", str(tmp_path / "runs")]) == 1
    assert "exists" in capsys.readouterr().err
    assert main(["train", "--config", str(config), "--hyperparams", "gamma", "--out", str(tmp_path / "r")]) == 1
    assert "key=value" in capsys.readouterr().err
    assert main(["train", "--config", str(config), "--env-kwargs", "obs_mode=image", "--out", str(tmp_path / "r")]) == 1
    assert "use MultiInputPolicy" in capsys.readouterr().err


def test_model_files_are_checked(tmp_path):
    bad = tmp_path / "model.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ModelError, match="not a stable-baselines3 model zip"):
        load_policy(bad)
    with pytest.raises(ModelError, match="no such model file"):
        load_policy(tmp_path / "missing.zip")


def _fake_agent(root: Path) -> None:
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", gym.make("SparusMSIS-v0"), n_steps=64, batch_size=32, policy_kwargs={"net_arch": [8]})
    model.save(root / "tiny.zip")
    entry = {"file": "tiny.zip", "sha256": sha256(root / "tiny.zip")}
    (root / "manifest.json").write_text(json.dumps({"tiny": {"algo": "ppo", "files": {"model": entry}}}))


def test_agent_checksums_are_verified_and_a_tampered_file_refused(tmp_path):
    _fake_agent(tmp_path)
    assert agent_names(tmp_path) == ["tiny"]
    assert agent_files("tiny", tmp_path)["model"] == tmp_path / "tiny.zip"
    with open(tmp_path / "tiny.zip", "ab") as f:
        f.write(b"\0")
    with pytest.raises(AgentChecksumError, match="refusing to load it"):
        agent_files("tiny", tmp_path)
    with pytest.raises(ValueError, match="no shipped agent 'nope'"):
        agent_files("nope", tmp_path)


def test_a_model_refuses_an_env_with_another_observation(tmp_path):
    _fake_agent(tmp_path)
    policy = load_policy(tmp_path / "tiny.zip", vecnormalize=False)
    with pytest.raises(ModelError, match="expects observations"):
        policy.check_space(gym.make("SparusMSIS-v0", observation={"sectors": 12}).observation_space)


def test_a_model_is_not_scored_without_its_normalisation_statistics(tmp_path, capsys):
    import shutil

    from sparus_gym.cli import main

    _fake_agent(tmp_path)
    model = tmp_path / "tiny.zip"
    # Nothing beside it: refused, saying what is missing and how to go on.
    with pytest.raises(ModelError, match=r"no VecNormalize statistics found .* --vecnormalize PATH, or --no-vecno"):
        load_policy(model)
    args = ["evaluate", "--policy", str(model), "--map", "breakwater", "--episodes", "1", "--out", str(tmp_path / "o")]
    assert main(args) == 1 and "no VecNormalize statistics found" in capsys.readouterr().err
    assert main([*args, "--no-vecnormalize"]) == 0  # stated trained without: scored as it is
    # Statistics where rl_zoo3 keeps them, <run>/<env id>/vecnormalize.pkl, are found; so is a given path.
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    stats = tmp_path / "stats.pkl"  # statistics of the tiny model's sectors observation
    VecNormalize(DummyVecEnv([lambda: gym.make("SparusMSIS-v0")])).save(stats)
    (tmp_path / "SparusMSIS-v0").mkdir()
    shutil.copy(stats, tmp_path / "SparusMSIS-v0" / "vecnormalize.pkl")
    assert load_policy(model).normalizer is not None
    assert load_policy(model, vecnormalize=stats).normalizer is not None
    with pytest.raises(ModelError, match="no such VecNormalize statistics file"):
        load_policy(model, vecnormalize=tmp_path / "nope.pkl")


@pytest.mark.slow  # over 15 s on 2 cores: the CI's slow tier runs it
def test_a_model_scored_on_another_env_than_its_own_is_flagged(tmp_path, capsys):
    _fake_agent(tmp_path)
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    model = run / "checkpoints" / "rl_model_64_steps.zip"
    shutil.copy(tmp_path / "tiny.zip", model)
    # The maps, the observation mode and the reward are not the policy's env: only the sonar differs.
    trained = {"map_weights": {"columns": 3}, "map_params": {"columns": {"clearance": 0.7}}, "sonar": {"range": 30.0},
               "reward": {"collision": -10.0, "progress_metric": "geodesic"}}
    (run / "config.yaml").write_text(yaml.safe_dump({"algo": "ppo", "env_kwargs": trained}))
    out = tmp_path / "o"
    args = ["evaluate", "--policy", str(model), "--map", "breakwater", "--episodes", "1", "--no-vecnormalize",
            "--out", str(out)]
    assert main(args) == 0
    warning = (f"{model} was trained on another env config ({run / 'config.yaml'}): sonar.range 30.0 there, 50.0 "
               "here; to score it as trained, give those values with --env-config")
    assert f"sparus-gym: warning: {warning}\n" in capsys.readouterr().err
    assert json.loads((out / "results.json").read_text())["warnings"] == [warning]
    # Scored on the env it was trained on: nothing to say.
    same = write(tmp_path, {"sonar": {"range": 30.0}}, "env.yaml")
    assert main([*args, "--env-config", str(same), "--overwrite"]) == 0
    assert "trained on another env config" not in capsys.readouterr().err
    assert json.loads((out / "results.json").read_text())["warnings"] == []
    # A shipped agent's manifest says what it was trained on.
    assert agent_env_kwargs("ppo-mixed") == {"obs_mode": "sectors-route-arcs"}
    assert agent_env_kwargs("ppo-dwa-residual")["action_mode"] == "dwa-residual"
    (run / "config.yaml").write_text(yaml.safe_dump({"algo": "ppo", "env_kwargs": ["sonar"]}))
    assert main(args) == 1
    assert f"{run / 'config.yaml'}: env_kwargs must be a mapping, got ['sonar']" in capsys.readouterr().err


@pytest.mark.parametrize("name", agent_names())
def test_every_shipped_agent_loads_by_name_with_its_checksum(name, tmp_path):
    from sparus_gym.evaluation.episodes import make_policy

    policy, modes = make_policy(name)
    env = gym.make("SparusMSIS-v0", **modes)
    policy.check_space(env.observation_space)
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs, deterministic=True)
    assert env.action_space.contains(action.astype("float32"))
    shutil.copytree(Path(agent_files(name)["model"]).parent, tmp_path / "agents")
    model = tmp_path / "agents" / agent_files(name)["model"].name
    model.write_bytes(model.read_bytes()[:-1] + bytes([model.read_bytes()[-1] ^ 1]))
    with pytest.raises(AgentChecksumError):
        agent_files(name, tmp_path / "agents")


@pytest.mark.parametrize(
    ("algo", "policy", "hyperparams"),
    [
        ("recurrent_ppo", "MlpLstmPolicy", {"n_steps": 64, "batch_size": 32, "n_epochs": 1,
                                            "policy_kwargs": {"lstm_hidden_size": 16, "net_arch": [16]}}),
        ("sac", "MlpPolicy", {"learning_starts": 64, "batch_size": 32, "buffer_size": 1000,
                              "policy_kwargs": {"net_arch": [16]}}),
    ],
)
def test_recurrent_ppo_and_sac_train_through_the_same_path(tmp_path, algo, policy, hyperparams):
    data = {**TINY, "algo": algo, "policy": policy, "hyperparams": hyperparams, "total_timesteps": 192,
            "eval": {"suites": ["columns-val"], "episodes": 1, "freq": 10_000}}
    run = tmp_path / "run"
    assert train(load_train_config(write(tmp_path, data)), run) == 0
    policy_ = load_policy(run / "final_model.zip")
    env = gym.make("SparusMSIS-v0", map="columns")
    obs, _ = env.reset(seed=0)
    state, start = None, [True]
    for _ in range(3):  # the recurrent state threads through predict
        action, state = policy_.predict(obs, state=state, episode_start=start, deterministic=True)
        obs, *_ = env.step(action)
        start = [False]
    assert (state is not None) == (algo == "recurrent_ppo")


@pytest.mark.slow
def test_rl_zoo3_trains_the_registered_env(tmp_path):
    pytest.importorskip("rl_zoo3")
    import subprocess
    import sys

    conf = Path(__file__).resolve().parent.parent / "configs" / "zoo" / "ppo.yml"
    for extra in ([], ["--conf-file", str(conf)]):
        done = subprocess.run(
            [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "SparusMSIS-v0", "--gym-packages",
             "sparus_gym", "-n", "2048", "--log-folder", str(tmp_path / "logs"), *extra],
            capture_output=True, text=True, timeout=600,
        )
        assert done.returncode == 0, done.stderr[-2000:]
    assert len(list((tmp_path / "logs" / "ppo").glob("SparusMSIS-v0_*/SparusMSIS-v0.zip"))) == 2


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_ctrl_c_saves_a_checkpoint_and_the_workers_let_the_main_process_do_it(tmp_path, signame):
    import re
    import signal
    import subprocess
    import sys
    import time

    data = {**TINY, "vec_env": "subproc", "n_envs": 2, "total_timesteps": 10_000_000, "checkpoint_freq": 256,
            "eval": {"suites": ["columns-val"], "episodes": 1, "freq": 10_000_000}}
    config = write(tmp_path, data)
    # A background shell may start us with SIGINT ignored; a terminal's Ctrl-C would not be.
    proc = subprocess.Popen(
        [sys.executable, "-m", "sparus_gym.cli", "train", "--config", str(config), "--out", str(tmp_path / "runs")],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    checkpoints = tmp_path / "runs" / "ppo-tiny-0" / "checkpoints"
    deadline = time.time() + 180
    while not list(checkpoints.glob("rl_model_*_steps.zip")) and time.time() < deadline and proc.poll() is None:
        time.sleep(0.5)
    proc.send_signal(getattr(signal, signame))
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, out[-2000:]
    steps = int(re.search(r"interrupted at (\d+) steps", out).group(1))
    assert (checkpoints / f"rl_model_{steps}_steps.zip").is_file()
    assert (checkpoints / f"rl_model_vecnormalize_{steps}_steps.pkl").is_file()


@pytest.mark.slow  # over 15 s on 2 cores: the CI's slow tier runs it
def test_init_from_fine_tunes_a_model_with_its_statistics(tmp_path):
    first = tmp_path / "first"
    assert train(load_train_config(write(tmp_path, TINY)), first) == 0
    data = {**TINY, "init_from": str(first / "final_model.zip"), "total_timesteps": 256}
    second = tmp_path / "second"
    assert train(load_train_config(write(tmp_path, data, "tune.yaml")), second) == 0
    tuned, base = load_policy(second / "final_model.zip"), load_policy(first / "final_model.zip")
    assert tuned.model.num_timesteps == 256  # counted from 0 again
    # The statistics went on from the first run's: more observations behind them.
    assert tuned.normalizer.obs_rms.count > base.normalizer.obs_rms.count
    with pytest.raises(TrainingError, match="no model file"):
        train(load_train_config(write(tmp_path, {**data, "init_from": str(tmp_path / "nope.zip")}, "bad.yaml")),
              tmp_path / "third")


@pytest.mark.slow
def test_cli_trains_a_few_thousand_steps_on_subprocesses_and_evaluates(tmp_path):
    data = {**TINY, "vec_env": "subproc", "n_envs": 2, "total_timesteps": 4096,
            "hyperparams": {**TINY["hyperparams"], "n_steps": 512}, "checkpoint_freq": 2048,
            "eval": {"suites": ["rocks-val", "columns-val"], "episodes": 2, "freq": 2048}}
    config = write(tmp_path, data)
    assert main(["train", "--config", str(config), "--seed", "2", "--out", str(tmp_path / "runs")]) == 0
    run = tmp_path / "runs" / "ppo-tiny-2"
    assert load_policy(run / "final_model.zip").model.num_timesteps == 4096
    assert json.loads((run / "summary.json").read_text())["steps"] == 4096
    out = tmp_path / "eval"
    assert main(["evaluate", "--policy", str(run / "best_model.zip"), "--suite", "rocks-eval", "--episodes", "2",
                 "--workers", "2", "--out", str(out)]) == 0
    assert json.loads((out / "results.json").read_text())["results"][0]["episodes"] == 2
