"""The native vector env and the SB3 adapters against the single env: exact equivalence, API contracts."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from trajectories import equal

import sparus_gym
from sparus_gym.config import OBS_MODES, ConfigError
from sparus_gym.envs import SparusMSISVectorEnv
from sparus_gym.envs.sparus_msis import row_of
from sparus_gym.maps import Current, Goal, Map, Start

MODES = OBS_MODES
N = 3
LIMIT = 25  # short episodes, so every run crosses several resets


def _actions(rng: np.random.Generator) -> np.ndarray:
    a = rng.uniform(-1, 1, (N, 2))
    a[:, 0] = rng.uniform(0.5, 1.0, N)  # mostly ahead, so episodes meet obstacles
    return a


def _info_row(infos: dict, i: int) -> dict:
    """Env ``i``'s info out of a vector env's dict of arrays, in the single env's types."""
    out = {}
    for key, value in infos.items():
        if key.startswith("_") or key in ("final_obs", "final_info"):
            continue
        out[key] = value[i] if value.ndim == 2 else value[i].item()  # the poses stay arrays
    return out


def _singles(mode: str, seeds: list[int]) -> list[tuple[gym.Env, tuple]]:
    envs = [gym.make("SparusMSIS-v0", obs_mode=mode, max_episode_steps=LIMIT) for _ in seeds]
    return [(env, env.reset(seed=s)) for env, s in zip(envs, seeds, strict=True)]


@pytest.mark.parametrize("mode", MODES)
def test_batch_rows_follow_single_envs_exactly_across_resets_next_step(mode):
    venv = gym.make_vec("SparusMSIS-v0", num_envs=N, obs_mode=mode, max_episode_steps=LIMIT)
    assert isinstance(venv, SparusMSISVectorEnv)
    obs, infos = venv.reset(seed=7)
    singles = _singles(mode, [7 + i for i in range(N)])
    for i, (_, (o, info)) in enumerate(singles):
        assert equal(row_of(obs, i), o) and equal(_info_row(infos, i), info)
    rng = np.random.default_rng(0)
    pending = [False] * N  # the single env ended: the vector env resets it on this step
    ends = 0
    for _ in range(3 * LIMIT):
        actions = _actions(rng)
        obs, reward, terminated, truncated, infos = venv.step(actions)
        for i, (env, _) in enumerate(singles):
            if pending[i]:  # NEXT_STEP: this step is the reset; its action is ignored
                o, info = env.reset()
                r, te, tr = 0.0, False, False
                pending[i] = False
            else:
                o, r, te, tr, info = env.step(actions[i])
                pending[i] = te or tr
                ends += te or tr
            assert equal(row_of(obs, i), o)
            assert (reward[i], terminated[i], truncated[i]) == (r, te, tr)
            assert equal(_info_row(infos, i), info)  # a reset row's reward terms are 0.0, as after reset()
    assert ends >= 2 * N


@pytest.mark.parametrize("mode", MODES)
def test_batch_rows_follow_single_envs_exactly_same_step(mode):
    venv = gym.make_vec("SparusMSIS-v0", num_envs=N, obs_mode=mode, max_episode_steps=LIMIT,
                        autoreset_mode=AutoresetMode.SAME_STEP)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, _ = venv.reset(seed=[3, 11, 5])
    singles = _singles(mode, [3, 11, 5])
    rng = np.random.default_rng(1)
    ends = 0
    for _ in range(2 * LIMIT + 3):
        actions = _actions(rng)
        obs, reward, terminated, truncated, infos = venv.step(actions)
        for i, (env, _) in enumerate(singles):
            o, r, te, tr, info = env.step(actions[i])
            assert (reward[i], terminated[i], truncated[i]) == (r, te, tr)
            if te or tr:
                ends += 1
                assert infos["_final_obs"][i] and equal(infos["final_obs"][i], o)
                assert equal(_info_row(infos["final_info"], i), info)
                o, info = env.reset()
            assert equal(row_of(obs, i), o)
            assert equal(_info_row(infos, i), info)
    assert ends >= 2 * N


def test_terminations_reset_rows_alone():
    # Env 1 starts facing out of a small map and leaves it within seconds; the others go on.
    edge = Map("edge", (60.0, 20.0), 4.0, Start(5.0, 10.0, 3.1416), Goal(50.0, 10.0, 2.0), (), Current(0.0, 0.0))
    venv = gym.make_vec("SparusMSIS-v0", num_envs=N)
    venv.reset(seed=0, options={"map": [None, edge, None]})
    single = gym.make("SparusMSIS-v0")
    single.reset(seed=1, options={"map": edge})
    for _ in range(100):
        _, _, terminated, _, infos = venv.step(np.tile([1.0, 0.0], (N, 1)))
        _, _, te, _, info = single.step(np.array([1.0, 0.0]))
        assert terminated[1] == te
        if te:
            break
    assert te and infos["out_of_bounds"].tolist() == [False, True, False] and info["out_of_bounds"]
    _, reward, terminated, _, infos = venv.step(np.zeros((N, 2)))
    assert reward[1] == 0.0 and not terminated[1] and infos["time"][1] == 0.0 and infos["time"][0] > 0


def test_spaces_info_masks_and_metadata():
    venv = gym.make_vec("SparusMSIS-v0", num_envs=4, obs_mode="image")
    single = gym.make("SparusMSIS-v0", obs_mode="image")
    assert venv.single_observation_space == single.observation_space
    assert venv.single_action_space == single.action_space
    assert venv.observation_space["image"].shape == (4, *single.observation_space["image"].shape)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, infos = venv.reset(seed=0)
    assert venv.observation_space.contains(obs)
    obs, reward, terminated, truncated, infos = venv.step(venv.action_space.sample())
    assert venv.observation_space.contains(obs) and reward.shape == terminated.shape == truncated.shape == (4,)
    _, info = single.reset(seed=0)
    assert {key for key in infos if not key.startswith("_")} == set(info)
    for key in info:
        assert infos[f"_{key}"].tolist() == [True] * 4, key
    assert infos["pose"].shape == infos["pose_est"].shape == (4, 3)


def test_make_vec_takes_every_make_keyword_and_rejects_bad_ones():
    venv = gym.make_vec("SparusMSIS-v0", num_envs=2, map="breakwater", obs_mode="dict",
                        sonar={"intensity_model": "thesis", "range": 30.0}, current={"speed": 0.3},
                        config={"navigation": {"drift": 0.0}})
    assert venv.config.sonar.range == 30.0 and venv.config.navigation.drift == 0.0
    assert venv.sim.max_episode_steps == sparus_gym.MAX_EPISODE_STEPS
    venv.reset(seed=0)
    assert [m.name for m in venv.sim.maps] == ["breakwater", "breakwater"]
    with pytest.raises(ConfigError, match="unknown config key 'rnage'"):
        gym.make_vec("SparusMSIS-v0", num_envs=2, sonar={"rnage": 30.0})
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros(2))
    with pytest.raises(ValueError, match="NaN"):
        venv.step(np.array([[0.0, np.nan], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="one per env"):
        venv.reset(seed=[1, 2, 3])


def test_max_episode_steps_truncates_inside():
    venv = gym.make_vec("SparusMSIS-v0", num_envs=2, map="breakwater", max_episode_steps=4)
    venv.reset(seed=0)
    for _ in range(3):
        _, _, terminated, truncated, _ = venv.step(np.zeros((2, 2)))
        assert not truncated.any()
    _, _, terminated, truncated, _ = venv.step(np.zeros((2, 2)))
    assert truncated.all() and not terminated.any()


def test_disabled_autoreset_needs_a_reset_mask():
    venv = gym.make_vec("SparusMSIS-v0", num_envs=2, map="breakwater", max_episode_steps=2,
                        autoreset_mode=AutoresetMode.DISABLED)
    venv.reset(seed=0)
    venv.step(np.zeros((2, 2)))
    venv.step(np.zeros((2, 2)))
    with pytest.raises(RuntimeError, match="reset them with reset_mask"):
        venv.step(np.zeros((2, 2)))
    _, infos = venv.reset(options={"reset_mask": np.array([True, False])})
    assert infos["time"].tolist() == [0.0, 1.0]


def test_rgb_array_renders_env_0():
    venv = gym.make_vec("SparusMSIS-v0", num_envs=2, map="columns", render_mode="rgb_array")
    single = gym.make("SparusMSIS-v0", map="columns", render_mode="rgb_array")
    venv.reset(seed=4)
    single.reset(seed=4)
    for _ in range(3):
        venv.step(np.tile([1.0, 0.2], (2, 1)))
        single.step(np.array([1.0, 0.2]))
    assert np.array_equal(venv.render(), single.render())


# -- stable-baselines3 ---------------------------------------------------------------------------


def test_sb3_adapter_ends_episodes_as_sb3_does():
    from stable_baselines3.common.vec_env import VecEnv

    from sparus_gym.training.sb3 import BatchedVecEnv

    venv = BatchedVecEnv(N, max_episode_steps=LIMIT, obs_mode="dict")
    assert isinstance(venv, VecEnv)
    venv.seed(20)
    obs = venv.reset()
    singles = _singles("dict", [20 + i for i in range(N)])
    rng = np.random.default_rng(2)
    ends = 0
    for _ in range(LIMIT + 2):
        actions = _actions(rng)
        obs, rewards, dones, infos = venv.step(actions)
        for i, (env, _) in enumerate(singles):
            o, r, te, tr, info = env.step(actions[i])
            assert rewards[i] == np.float32(r) and dones[i] == (te or tr)
            row = {k: v for k, v in infos[i].items() if k not in ("TimeLimit.truncated", "terminal_observation")}
            assert equal(row, info)  # an ended env's info is its last step's, as in SB3
            if te or tr:
                ends += 1
                assert equal(infos[i]["terminal_observation"], o)
                assert infos[i]["TimeLimit.truncated"] == (tr and not te)
                o, info = env.reset()
                assert equal(venv.reset_infos[i], info)
            assert equal(row_of(obs, i), o)
    assert ends >= N
    assert venv.get_attr("render_mode") == [None] * N
    assert [m.name for m in venv.get_attr("map")] == [env.unwrapped.map.name for env, _ in singles]
    assert venv.env_is_wrapped(gym.Wrapper) == [False] * N
    assert venv.get_attr("num_envs", indices=[1, 2]) == [N, N]
    assert [a is None for a in venv.env_method("render", indices=[0])] == [True]  # no render_mode
    venv.close()


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_sb3_adapter_split_over_workers_gives_the_same_batch():
    from sparus_gym.training.sb3 import BatchedSubprocVecEnv, BatchedVecEnv

    one, split = BatchedVecEnv(3, map="rocks"), BatchedSubprocVecEnv(3, workers=2, map="rocks")
    try:
        one.seed(5)
        split.seed(5)
        assert np.array_equal(one.reset(), split.reset())
        rng = np.random.default_rng(3)
        for _ in range(20):
            actions = rng.uniform(-1, 1, (3, 2))
            a, b = one.step(actions), split.step(actions)
            assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and np.array_equal(a[2], b[2])
        assert [m.name for m in split.get_attr("map")] == [m.name for m in one.get_attr("map")]
        # VecEnv.__init__ keeps only render_modes; video recorders read render_fps (30 fps without it).
        assert split.metadata == one.metadata == gym.make("SparusMSIS-v0").metadata
    finally:
        one.close()
        split.close()


def test_ppo_learns_on_the_batched_vec_env():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from sparus_gym.training.sb3 import BatchedVecEnv

    venv = VecNormalize(VecMonitor(BatchedVecEnv(4, max_episode_steps=40, map="columns")))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(512)
    assert model.num_timesteps == 512
    # Episodes of 40 steps ended several times, and VecMonitor saw them through the adapter's infos.
    assert len(model.ep_info_buffer) >= 4 and all(ep["l"] <= 40 for ep in model.ep_info_buffer)
