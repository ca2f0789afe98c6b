"""What clients of the env need of it: infos they can batch (Gymnasium, SB3, TorchRL) and videos at its fps."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # before pygame opens a display

import gymnasium as gym
import numpy as np
import pytest

from sparus_gym.envs.simulation import REWARD_TERMS

REWARD_KEYS = {f"reward_{term}" for term in REWARD_TERMS}
SB3_KEYS = {"TimeLimit.truncated", "terminal_observation"}


def _check_single_info(info: dict) -> None:
    """Every value a number or a float64 pose of shape (3,): what a vector env batches into plain arrays."""
    assert REWARD_KEYS <= set(info)
    for key in ("pose", "pose_est"):
        assert isinstance(info[key], np.ndarray), key
        assert info[key].dtype == np.float64 and info[key].shape == (3,), key
    for key, value in info.items():
        if key not in ("pose", "pose_est"):
            assert isinstance(value, bool | float), (key, value)


def test_single_env_info_is_numbers_with_the_same_keys_at_reset_and_step():
    env = gym.make("SparusMSIS-v0", map="breakwater")
    _, first = env.reset(seed=0)
    _check_single_info(first)
    assert all(first[key] == 0.0 for key in REWARD_KEYS)
    _, reward, _, _, info = env.step(np.array([1.0, 0.2]))
    _check_single_info(info)
    assert set(info) == set(first)
    assert reward == pytest.approx(sum(info[key] for key in REWARD_KEYS))
    assert info["reward_time"] == pytest.approx(-0.05)
    assert info["pose"][0] != first["pose"][0]


def _check_vector_infos(infos: dict, n: int, keys: set[str]) -> None:
    assert {k for k in infos if not k.startswith("_")} == keys
    for key in keys:
        assert infos[f"_{key}"].tolist() == [True] * n, key
        assert infos[key].dtype != object, key
    assert infos["pose"].dtype == infos["pose_est"].dtype == np.float64
    assert infos["pose"].shape == infos["pose_est"].shape == (n, 3)


def test_gymnasium_and_native_vector_envs_batch_the_same_keys_into_plain_arrays():
    single = gym.make("SparusMSIS-v0", map="breakwater")
    _, info = single.reset(seed=0)
    keys = set(info)
    for mode in ("sync", "vector_entry_point"):
        venv = gym.make_vec("SparusMSIS-v0", num_envs=2, vectorization_mode=mode, map="breakwater")
        _, infos = venv.reset(seed=0)
        _check_vector_infos(infos, 2, keys)
        assert np.array_equal(infos["pose"][0], info["pose"]), mode
        _, reward, _, _, infos = venv.step(np.tile([1.0, 0.0], (2, 1)))
        _check_vector_infos(infos, 2, keys)
        assert np.allclose(sum(infos[key] for key in REWARD_KEYS), reward), mode
        venv.close()


def test_sb3_adapter_infos_are_the_single_envs():
    from sparus_gym.training.sb3 import BatchedVecEnv

    single = gym.make("SparusMSIS-v0", map="breakwater", max_episode_steps=3)
    _, first = single.reset(seed=4)
    venv = BatchedVecEnv(2, max_episode_steps=3, map="breakwater")
    venv.seed(4)
    venv.reset()
    for info in venv.reset_infos:
        _check_single_info(info)
        assert set(info) == set(first)
    assert np.array_equal(venv.reset_infos[0]["pose"], first["pose"])
    for _ in range(3):
        _, _, dones, infos = venv.step(np.tile([1.0, 0.0], (2, 1)))
        _, _, _, _, info = single.step(np.array([1.0, 0.0]))
        for row in infos:
            _check_single_info({k: v for k, v in row.items() if k not in SB3_KEYS})
            assert set(row) - SB3_KEYS == set(info)
        assert np.array_equal(infos[0]["pose"], info["pose"])
        assert np.array_equal(infos[0]["pose_est"], info["pose_est"])
    assert dones.all()
    venv.close()


@pytest.mark.slow  # TorchRL's import and two worker processes take about 30 s
def test_torchrl_gym_env_resets_and_rolls_out():
    torchrl_envs = pytest.importorskip("torchrl.envs")
    import torch

    env = torchrl_envs.GymEnv("sparus_gym:SparusMSIS-v0", num_envs=2, map="breakwater")
    try:
        td = env.reset()
        assert td["pose"].shape == (2, 3) and td["pose"].dtype == torch.float64
        assert (td["reward_progress"] == 0).all()
        rollout = env.rollout(4)
        assert rollout.batch_size == (2, 4)
        nxt = rollout["next"]
        assert nxt["pose"].shape == nxt["pose_est"].shape == (2, 4, 3)
        terms = sum(nxt[key] for key in REWARD_KEYS)
        assert torch.allclose(terms.float(), nxt["reward"][..., 0], atol=1e-5)
        assert (nxt["time"][:, -1] == 2.0).all()
    finally:
        env.close()


def _video_fps_and_frames(path: Path) -> tuple[float, int]:
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    return meta["fps"], sum(1 for _ in reader)


def test_sb3_adapter_keeps_the_single_envs_metadata_and_videos_its_fps(tmp_path):
    from stable_baselines3.common.vec_env import VecVideoRecorder

    from sparus_gym.training.sb3 import BatchedVecEnv

    single = gym.make("SparusMSIS-v0", render_mode="rgb_array")
    venv = BatchedVecEnv(2, render_mode="rgb_array", map="breakwater")
    assert venv.metadata == single.metadata and venv.metadata["render_fps"] == 10
    recorder = VecVideoRecorder(venv, str(tmp_path / "videos"), lambda step: step == 0, video_length=3)
    assert recorder.frames_per_sec == 10
    recorder.reset()
    for _ in range(3):
        recorder.step(np.tile([1.0, 0.0], (2, 1)))
    recorder.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    # The reset's frame and three steps' (it stops after video_length frames past the first).
    assert len(videos) == 1 and _video_fps_and_frames(videos[0]) == (10, 4)


def test_record_video_writes_an_mp4_at_the_envs_fps(tmp_path):
    from gymnasium.wrappers import RecordVideo  # needs moviepy, from the render extra

    env = gym.make("SparusMSIS-v0", render_mode="rgb_array", map="breakwater", max_episode_steps=4)
    env = RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda episode: episode == 0, disable_logger=True)
    env.reset(seed=0)
    truncated = False
    while not truncated:
        _, _, _, truncated, _ = env.step(np.array([1.0, 0.0]))
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 0
    assert _video_fps_and_frames(videos[0]) == (10, 5)  # the reset's frame and four steps'
