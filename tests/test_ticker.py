"""Progress lines off a terminal (sparus_gym.ticker): the throttled printer and the commands that use it."""

from __future__ import annotations

import re

import pytest
import yaml

import sparus_gym.ticker as ticker
from configs import tiny_training
from sparus_gym.cli import main
from sparus_gym.ticker import Ticker, duration


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_a_line_at_most_every_30_s_with_rate_and_eta_and_one_at_the_end():
    clock, lines = FakeClock(), []
    t = Ticker("evaluate dwa rocks-eval", 100, "episodes", clock=clock, write=lines.append)
    clock.now += 29.0
    assert not t.update(20) and lines == []
    clock.now += 1.0
    assert t.update(24)
    assert lines == ["evaluate dwa rocks-eval: 24/100 episodes, 0.8/s, ETA 95 s"]
    clock.now += 10.0
    assert not t.update(30, "ignored")
    clock.now += 20.0
    assert t.update(48, "latest validation success 0.4")
    assert lines[-1] == "evaluate dwa rocks-eval: 48/100 episodes, 0.8/s, ETA 65 s, latest validation success 0.4"
    clock.now += 1.0
    assert t.update(100)  # the end, without waiting, once lines were printed
    assert lines[-1] == "evaluate dwa rocks-eval: 100/100 episodes, 1.6/s, 61 s"
    clock.now += 60.0
    assert not t.update(100) and len(lines) == 3


def test_a_short_job_prints_nothing_and_a_resumed_one_counts_its_own_rate():
    clock, lines = FakeClock(), []
    t = Ticker("x", 5, "maps", clock=clock, write=lines.append)
    clock.now += 2.0
    assert not t.update(5) and lines == []
    t = Ticker("train ppo-0", 2_000_000, "steps", start=1_000_000, clock=clock, write=lines.append)
    clock.now += 30.0
    assert t.update(1_090_000)
    assert lines == ["train ppo-0: 1090000/2000000 steps, 3000/s, ETA 5 min"]
    slow = Ticker("tune mixed", 4, "trials", clock=clock, write=lines.append)
    clock.now += 600.0
    assert slow.update(1)
    assert lines[-1] == "tune mixed: 1/4 trials, 10 min each, ETA 30 min"
    assert [duration(s) for s in (79, 7199, 12_600)] == ["79 s", "120 min", "3.5 h"]


@pytest.fixture
def every_update(monkeypatch):
    """A line on every update (the commands' tests would otherwise wait 30 s for one)."""
    monkeypatch.setattr(ticker, "EVERY", 0.0)


def test_evaluate_off_a_terminal_prints_progress_lines(every_update, tmp_path, capsys):
    assert main(["evaluate", "--policy", "straight", "--map", "breakwater", "--episodes", "3",
                 "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert re.search(r"^evaluate straight breakwater: 1/3 episodes, [\d.]+/s, ETA \d+ s$", err, re.M), err
    assert re.search(r"^evaluate straight breakwater: 3/3 episodes, [\d.]+/s, \d+ s$", err, re.M), err


def test_show_of_a_suite_off_a_terminal_prints_progress_lines(every_update, tmp_path, capsys):
    assert main(["show", "traps-val", "--maps", "2", "--out", str(tmp_path / "t.png")]) == 0
    err = capsys.readouterr().err
    assert re.search(r"^show traps-val: 1/2 maps, .*ETA", err, re.M) and "show traps-val: 2/2 maps" in err


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_train_off_a_terminal_prints_steps_rate_eta_and_the_latest_validation(every_update, tmp_path, capsys):
    # One rollout of 2 x 64 steps, validated at its end.
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(tiny_training(total_timesteps=128, checkpoint_freq=128)))
    assert main(["train", "--config", str(tmp_path / "c.yaml"), "--out", str(tmp_path), "--name", "run"]) == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("train run: ")]
    assert re.fullmatch(r"train run: 2/128 steps, [\d.]+/s, ETA \d+ (s|min)", lines[0]), lines[0]
    assert not any("validation" in line for line in lines[:-1])
    assert re.fullmatch(r"train run: 128/128 steps, [\d.]+/s, \d+ (s|min), latest validation success [\d.]+",
                        lines[-1]), lines[-1]


def test_pretraining_says_each_round_and_what_is_left(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import PPO

    from sparus_gym.training.config import PretrainSettings
    from sparus_gym.training.imitation import pretrain

    model = PPO("MlpPolicy", gym.make("SparusMSIS-v0"), policy_kwargs={"net_arch": [8]}, seed=0, device="cpu")
    settings = PretrainSettings(steps=16, round_steps=16, beta=(0.0,), n_envs=2, epochs=1, batch_size=16,
                                value_epochs=0, holdout=0.5)
    lines: list[str] = []
    pretrain(model, settings, {"map": "rocks"}, 0, tmp_path / "pretrain",
             lambda m: {"success_rate": 0.0, "collision_rate": 0.0, "mean_reward": 0.0}, lines.append)
    rounds = [line for line in lines if line.startswith("pretraining: ")]
    assert re.fullmatch(r"pretraining: 1/2 rounds, .*ETA .*", rounds[0]), lines
    assert re.fullmatch(r"pretraining: 2/2 rounds, .*, \d+ s", rounds[1]), lines


def test_a_sweep_says_each_finished_trial_and_every_30_s(monkeypatch):
    pytest.importorskip("ray.tune")
    from sparus_gym.training.sweeps import SweepConfig, _progress_callback, _trial_count

    sweep = SweepConfig(train="rocks", space={"hyperparams.learning_rate": {"grid": [1e-4, 3e-4, 1e-3]},
                                              "hyperparams.gamma": {"uniform": [0.9, 0.99]}},
                        seeds=(0, 1), num_samples=2)
    assert _trial_count(sweep) == 12
    clock, lines = FakeClock(), []
    callback = _progress_callback("tune mixed", 12, clock=clock, write=lines.append)

    class Trial:
        def __init__(self, status: str) -> None:
            self.status = status

    trials = [Trial("RUNNING"), Trial("RUNNING"), Trial("PENDING")]
    clock.now += 20.0
    callback.on_step_end(iteration=1, trials=trials)
    assert lines == []
    trials[0].status = "TERMINATED"
    callback.on_trial_complete(iteration=2, trials=trials, trial=trials[0])  # a line without waiting
    assert lines == ["tune mixed: 1/12 trials, 20 s each, ETA 4 min, 1 running"]
    clock.now += 30.0
    callback.on_step_end(iteration=3, trials=trials)
    assert lines[-1] == "tune mixed: 1/12 trials, 50 s each, ETA 9 min, 1 running"
    trials[1].status = "ERROR"
    callback.on_trial_error(iteration=4, trials=trials, trial=trials[1])
    assert lines[-1] == "tune mixed: 2/12 trials, 25 s each, ETA 4 min, 0 running, 1 failed"
