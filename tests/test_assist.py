"""The residual action mode: the vehicle is sent the DWA's command plus the agent's action."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from sparus_gym.baselines import make_baseline

import sparus_gym  # noqa: F401
from sparus_gym.config import ConfigError
from sparus_gym.envs.vector import SparusMSISVectorEnv
from sparus_gym.evaluation.episodes import make_policy, modes_of
from sparus_gym.evaluation.models import action_mode_of, obs_mode_of

MODE = {"obs_mode": "sectors-route-arcs", "action_mode": "dwa-residual"}


def test_a_zero_action_drives_as_the_dwa_does_alone():
    assisted = gym.make("SparusMSIS-v0", **MODE)
    alone = gym.make("SparusMSIS-v0", obs_mode="dict")
    obs, _ = assisted.reset(seed=4, options={"map": "columns"})
    seen, _ = alone.reset(seed=4, options={"map": "columns"})
    dwa = make_baseline("dwa")
    for step in range(60):
        action, _ = dwa.predict(seen, episode_start=np.array([step == 0]), deterministic=True)
        assert np.array_equal(obs["assist"], action), step  # the env's DWA saw what the lone one sees
        seen, reward_alone, *_ = alone.step(action)
        obs, reward, *_ = assisted.step(np.zeros(2, dtype=np.float32))
        assert reward == reward_alone
        assert np.array_equal(obs["nav"][:10], seen["nav"])  # the same navigation, last command included
    trail = np.array(assisted.unwrapped.sim.trails[0])
    assert np.hypot(*(trail[-1] - trail[0])) > 5.0  # it went somewhere: 60 steps are 30 s


def test_the_command_sent_is_the_dwa_command_plus_the_action_clipped():
    env = gym.make("SparusMSIS-v0", **MODE)
    obs, _ = env.reset(seed=1)
    sim = env.unwrapped.sim
    for action in ([0.3, -0.2], [-1.0, 1.0], [1.0, 1.0], [-0.5, 0.0]):
        planned = obs["assist"].astype(np.float64)
        obs, *_ = env.step(np.array(action, dtype=np.float32))
        sent = np.clip(planned + action, -1.0, 1.0)
        assert np.allclose(sim.prev_action[0], sent, atol=1e-7), (planned, action)
        assert np.allclose(obs["nav"][8:10], sent, atol=1e-6)  # the observation's last command is what was sent


def test_each_planner_is_asked_once_per_state_and_restarted_with_its_env():
    venv = SparusMSISVectorEnv(2, max_episode_steps=5, **MODE)
    assist = venv.sim.assist
    calls: list[tuple[int, bool]] = []
    for i, planner in enumerate(assist.planners):
        act, reset, restarted = planner.act, planner.reset, [False]

        def counted_reset(index=0, reset=reset, restarted=restarted):
            restarted[0] = True
            return reset(index)

        def counted_act(obs, index=0, i=i, act=act, restarted=restarted):
            calls.append((i, restarted[0]))  # (the planner, whether it started an episode first)
            restarted[0] = False
            return act(obs, index)

        planner.reset, planner.act = counted_reset, counted_act
    venv.reset(seed=0)
    venv.sim.observe()  # a second look at the same state asks nobody
    assert calls == [(0, True), (1, True)]
    for _ in range(5):
        venv.step(np.zeros((2, 2)))
    assert calls[2:] == [(0, False), (1, False)] * 5  # once per step; the 5th step truncates
    venv.step(np.zeros((2, 2)))  # next-step autoreset: a new episode, the planners start over
    assert calls[12:] == [(0, True), (1, True)]


def test_the_config_rejects_an_unknown_action_mode_and_a_vector_observation():
    with pytest.raises(ConfigError, match="action_mode"):
        gym.make("SparusMSIS-v0", obs_mode="sectors-route", action_mode="residual")
    with pytest.raises(ConfigError, match="dict obs_mode"):
        gym.make("SparusMSIS-v0", action_mode="dwa-residual")  # obs_mode "sectors" has no key to show it


def test_a_model_of_the_residual_mode_is_scored_in_its_mode(tmp_path):
    from stable_baselines3 import PPO

    env = gym.make("SparusMSIS-v0", **MODE)
    space = env.observation_space
    assert (obs_mode_of(space), action_mode_of(space)) == ("sectors-route-arcs", "dwa-residual")
    model = PPO("MultiInputPolicy", env, n_steps=8, batch_size=8)
    model.save(tmp_path / "residual.zip")
    policy, modes = make_policy(str(tmp_path / "residual.zip"), vecnormalize=False)
    assert modes == MODE == modes_of(policy)
    assert make_policy("dwa")[1] == {"obs_mode": "dict", "action_mode": "direct"}
