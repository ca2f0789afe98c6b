"""Behaviour cloning and DAgger before PPO (sparus_gym.training.imitation, a training config's ``pretrain:``)."""

from __future__ import annotations

import csv
import json

import gymnasium as gym
import numpy as np
import pytest
import yaml
from sparus_gym.baselines import make_baseline
from stable_baselines3 import PPO

import sparus_gym.training.imitation as imitation
from configs import tiny_training
from sparus_gym.cli import main
from sparus_gym.evaluation.models import load_policy
from sparus_gym.training.config import TrainingError, load_train_config
from sparus_gym.training.imitation import CollectJob, action_error, collect, fit_policy
from sparus_gym.training.run import resume, train

OBS = gym.make("SparusMSIS-v0").observation_space.shape[0]  # the sectors observation's length
PRETRAIN = {"expert": "dwa", "steps": 160, "round_steps": 160, "beta": [0.0], "n_envs": 4, "workers": 1,
            "epochs": 2, "batch_size": 64, "value_epochs": 2, "holdout": 0.25}
TINY = tiny_training(eval={"suites": ["rocks-val"], "episodes": 1, "freq": 10_000}, pretrain=PRETRAIN)


def _untrained(tmp_path, net=(16,)):
    """A fresh PPO policy on the default sectors observation, saved as a learner for DAgger."""
    model = PPO("MlpPolicy", gym.make("SparusMSIS-v0"), policy_kwargs={"net_arch": list(net)}, seed=0, device="cpu")
    path = tmp_path / "learner.zip"
    model.save(path)
    return model, path


def _replay(seed: int, steps: int, learner=None):
    """Env 0 of a collection job, replayed on the single env: its sectors observations and the labels a
    fresh DWA gives on the dict observations of the same steps, with ``learner`` (or the DWA) driving."""
    env = gym.make("SparusMSIS-v0", map="rocks", obs_mode="dict")
    dwa = make_baseline("dwa")
    obs, _ = env.reset(seed=seed)
    seen, labels = [], []
    for t in range(steps):
        sectors = np.concatenate([obs["sectors"], obs["nav"]])
        label, _ = dwa.predict(obs, episode_start=np.array([t == 0]), deterministic=True)
        action = label if learner is None else learner.predict(sectors, deterministic=True)[0]
        seen.append(sectors)
        labels.append(label)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated or dwa.gave_up:
            break
    return np.array(seen), np.array(labels)


def test_the_expert_labels_the_states_whoever_drives(tmp_path):
    # Behaviour cloning: the DWA drives and its actions are the labels.
    job = CollectJob("dwa", {"map": "rocks"}, first=0, n_envs=2, steps=60, beta=1.0, seed=7)
    data = collect(job)
    assert data["obs"].shape == (60, 2, OBS) and data["action"].shape == (60, 2, 2)
    assert data["expert"].all()
    seen, labels = _replay(7, 60)
    k = len(labels)
    np.testing.assert_array_equal(data["obs"][:k, 0], seen)
    np.testing.assert_array_equal(data["action"][:k, 0], labels)
    again = collect(job)
    assert all(np.array_equal(data[key], again[key]) for key in data)  # reproducible
    # DAgger with beta 0: the learner drives every step, the DWA in shadow labels what it reaches.
    _, path = _untrained(tmp_path)
    learner = load_policy(path, vecnormalize=False)
    data = collect(CollectJob("dwa", {"map": "rocks"}, 0, 2, 60, 0.0, 7, learner=str(path)))
    assert not data["expert"].any()
    seen, labels = _replay(7, 60, learner)
    k = len(labels)
    np.testing.assert_array_equal(data["obs"][:k, 0], seen)
    np.testing.assert_array_equal(data["action"][:k, 0], labels)
    driven, _ = learner.predict(data["obs"][:k, 0], deterministic=True)
    assert np.abs(driven - labels).max() > 0.1  # the states are the learner's own, not the expert's


@pytest.mark.slow  # over 15 s on 2 cores: the CI's slow tier runs it
def test_a_fitted_policy_matches_the_expert_on_held_out_episodes(tmp_path):
    data = collect(CollectJob("dwa", {"map": "rocks"}, 0, 6, 120, 1.0, seed=11))
    obs, actions = data["obs"], data["action"]
    train_obs, train_act = obs[:, 1:].reshape(-1, OBS), actions[:, 1:].reshape(-1, 2)
    held_obs, held_act = obs[:, 0], actions[:, 0]  # env 0's episode, never fitted
    model, _ = _untrained(tmp_path, net=(64, 64))
    before = action_error(model.policy, held_obs, held_act)
    loss = fit_policy(model.policy, train_obs, train_act, epochs=30, batch_size=64, learning_rate=1e-3, seed=0)
    after = action_error(model.policy, held_obs, held_act)
    assert np.isfinite(loss)
    assert after < 0.5 * before, (before, after)


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_a_pretrain_config_trains_resumes_after_an_interrupted_round_and_evaluates(tmp_path, monkeypatch):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    cfg = load_train_config(path)
    run = tmp_path / "run"
    real = imitation.collect

    def interrupt_dagger(job):
        if job.beta < 1:
            raise KeyboardInterrupt
        return real(job)

    monkeypatch.setattr(imitation, "collect", interrupt_dagger)
    assert train(cfg, run) == 130
    assert (run / "pretrain" / "round_0.zip").is_file() and not (run / "pretrain" / "round_1.zip").exists()
    first = (run / "pretrain" / "round_0.npz").stat().st_mtime_ns
    monkeypatch.setattr(imitation, "collect", real)
    assert resume(run) == 0
    assert (run / "pretrain" / "round_0.npz").stat().st_mtime_ns == first  # round 0 loaded, not redone
    with open(run / "pretrain" / "pretrain.csv") as f:
        rounds = list(csv.DictReader(f))
    assert [r["round"] for r in rounds] == ["0", "1"] and [float(r["beta"]) for r in rounds] == [1.0, 0.0]
    assert all(float(r["held_action_mse"]) >= 0 for r in rounds) and "rocks-val_success_rate" in rounds[0]
    round_1 = np.load(run / "pretrain" / "round_1.npz")
    assert round_1["obs"].shape == (40, 4, OBS) and not round_1["expert"].any()
    with open(run / "evaluations.csv") as f:
        evaluations = list(csv.DictReader(f))
    assert evaluations[0]["timesteps"] == "0"  # the pretrained policy is a candidate for the best model
    final = load_policy(run / "final_model.zip")
    assert final.model.num_timesteps >= 256
    pretrained = load_policy(run / "pretrain" / "pretrained.zip")
    # PPO starts from the round that validated best (the latest of equals).
    from sparus_gym.training.validation import validation_score

    best = max((validation_score(r), int(r["round"])) for r in rounds)[1]
    chosen = load_policy(run / "pretrain" / f"round_{best}.zip")
    for a, b in zip(chosen.model.policy.action_net.parameters(), pretrained.model.policy.action_net.parameters(),
                    strict=True):
        assert np.array_equal(a.detach().numpy(), b.detach().numpy())
    # PPO starts from the pretrained statistics (and goes on updating them).
    assert pretrained.normalizer.obs_rms.count < final.normalizer.obs_rms.count
    out = tmp_path / "eval"
    assert main(["evaluate", "--policy", str(run / "best_model.zip"), "--suite", "rocks-val", "--episodes", "1",
                 "--out", str(out)]) == 0
    assert json.loads((out / "results.json").read_text())["results"][0]["episodes"] == 1


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"pretrain": {**PRETRAIN, "experts": "dwa"}}, "unknown pretrain key 'experts'"),
        ({"pretrain": {**PRETRAIN, "expert": "a-star"}}, "pretrain.expert must be a baseline"),
        ({"pretrain": {**PRETRAIN, "beta": [0.5, 1.5]}}, r"pretrain.beta: each round's share must be in \[0, 1\]"),
        ({"pretrain": {**PRETRAIN, "families": ["reefs"]}}, r"pretrain.families: unknown \['reefs'\]"),
        ({"pretrain": {**PRETRAIN, "steps": 0}}, "pretrain.steps must be a positive integer"),
        ({"pretrain": {**PRETRAIN, "workers": 8}}, r"pretrain.workers \(8\) must not exceed pretrain.n_envs \(4\)"),
        ({"pretrain": {**PRETRAIN, "epochs": "ten"}}, "pretrain.epochs must be an int"),
        ({"pretrain": "dwa"}, "pretrain must be a mapping"),
        ({"pretrain": {**PRETRAIN, "anchor": -1}}, "pretrain.anchor must be a number of 0 or more"),
        ({"algo": "sac", "hyperparams": {}}, "pretrain fits a feed-forward PPO policy"),
    ],
)
def test_bad_pretrain_sections_fail_with_the_key_named(tmp_path, change, message):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({**TINY, **change}))
    with pytest.raises(TrainingError, match=message):
        load_train_config(path)


def test_training_only_families_are_trained_and_collected_on_by_name():
    # arcs-bc-composed is arcs-bc with the composed layouts weighed in among the env's families.
    assert load_train_config("arcs-bc-composed") == load_train_config(
        "arcs-bc", {"env_kwargs": {"map_weights": {"composed": 1}}})
    config = load_train_config("arcs-bc", {"pretrain": {"families": ["rocks", "composed"]}})
    assert config.pretrain is not None and config.pretrain.families == ("rocks", "composed")


def _nll(policy, obs, actions) -> float:
    import torch

    with torch.no_grad():
        _, log_prob, _ = policy.evaluate_actions(policy.obs_to_tensor(obs)[0], torch.as_tensor(actions))
    return float(-log_prob.mean())


def test_the_expert_anchor_pulls_ppo_toward_the_labels_with_a_decaying_weight(tmp_path):
    from stable_baselines3.common.logger import configure

    from sparus_gym.training.sb3 import BatchedVecEnv

    folder = tmp_path / "pretrain"
    folder.mkdir()
    data = collect(CollectJob("dwa", {"map": "rocks"}, 0, 2, 50, 1.0, seed=3))
    np.savez(folder / "round_0.npz", **data)
    (folder / "round_0.zip").write_bytes(b"")  # the round counts as complete once its policy is saved
    obs, actions = data["obs"].reshape(-1, OBS), data["action"].reshape(-1, 2)
    model = PPO("MlpPolicy", BatchedVecEnv(2, map="rocks"), n_steps=64, batch_size=32, seed=0, device="cpu")
    model.set_logger(configure(None, []))
    anchor = imitation.expert_anchor(folder, weight=1.0, steps=1000, batch_size=32, seed=0)
    anchor.init_callback(model)
    before = _nll(model.policy, obs, actions)
    anchor.on_rollout_end()  # 64 x 2 / 32 = 4 likelihood steps at weight 1
    after = _nll(model.policy, obs, actions)
    assert after < before
    model.num_timesteps = 1000  # the weight has decayed to 0: the policy is left alone
    anchor.on_rollout_end()
    assert _nll(model.policy, obs, actions) == after
