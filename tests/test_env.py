"""Gymnasium and SB3 API conformance, determinism, pickling, vectorisation and bad input."""

from __future__ import annotations

import json
import math
import pickle
import re
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env
from trajectories import equal

import sparus_gym
from sparus_gym.config import OBS_MODES, ConfigError
from sparus_gym.envs.sparus_msis import reward_terms

MODES = OBS_MODES

# Warnings the checkers may raise that are expected for this env, each with its reason.
ALLOWED_WARNINGS = (
    # The dict mode's `detections` and `beams` are 2-D tables on purpose (rows of fields); SB3's
    # MultiInputPolicy flattens them, which is what a user of that mode wants.
    "has an unconventional shape (neither an image, nor a 1D vector)",
)


def _unexpected(caught: list[warnings.WarningMessage]) -> list[str]:
    return [str(w.message) for w in caught if not any(a in str(w.message) for a in ALLOWED_WARNINGS)]


@pytest.mark.parametrize("mode", MODES)
def test_gymnasium_check_env(mode):
    env = gym.make("SparusMSIS-v0", obs_mode=mode, map="columns", render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(env.unwrapped)
    assert _unexpected(caught) == []
    env.close()


@pytest.mark.parametrize("mode", MODES)
def test_sb3_check_env(mode):
    env = gym.make("SparusMSIS-v0", obs_mode=mode, map="rocks")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(env.unwrapped, warn=True)
    assert _unexpected(caught) == []


def rollout(env: gym.Env, seed: int, steps: int) -> list:
    obs, info = env.reset(seed=seed)
    trace = [(obs, info)]
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        action[0] = 0.8
        out = env.step(action)
        trace.append(out)
        if out[2] or out[3]:
            trace.append(env.reset())
    return trace


@pytest.mark.parametrize("mode", MODES)
def test_same_seed_same_actions_same_everything(mode):
    a = rollout(gym.make("SparusMSIS-v0", obs_mode=mode), 3, 120)
    b = rollout(gym.make("SparusMSIS-v0", obs_mode=mode), 3, 120)
    assert equal(a, b)
    c = rollout(gym.make("SparusMSIS-v0", obs_mode=mode), 4, 120)
    assert not equal(a, c)


_DIGEST = """
import hashlib, numpy as np, gymnasium as gym
env = gym.make("sparus_gym:SparusMSIS-v0")
obs, info = env.reset(seed=11)
h = hashlib.sha256(obs.tobytes())
rng = np.random.default_rng(0)
for _ in range(150):
    obs, r, te, tr, info = env.step(rng.uniform(-1, 1, 2))
    h.update(obs.tobytes()); h.update(np.float64(r).tobytes()); h.update(repr(sorted(info.items())).encode())
    if te or tr:
        obs, info = env.reset()
print(h.hexdigest())
"""


def test_determinism_across_processes():
    digests = {
        subprocess.run([sys.executable, "-c", _DIGEST], capture_output=True, text=True, check=True).stdout
        for _ in range(2)
    }
    assert len(digests) == 1


def test_module_colon_id_makes_without_importing_first():
    code = (
        "import gymnasium as gym, json, sys\n"
        "env = gym.make('sparus_gym:SparusMSIS-v0')\n"
        "print(json.dumps([env.spec.max_episode_steps, 'sparus_gym' in sys.modules]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == [sparus_gym.MAX_EPISODE_STEPS, True]


def test_registration_is_idempotent():
    import importlib

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        importlib.reload(sparus_gym)
    assert gym.spec("SparusMSIS-v0").max_episode_steps == 1200


def test_pickle_round_trip():
    env = gym.make("SparusMSIS-v0", map="columns", sonar={"intensity_model": "thesis"})
    clone = pickle.loads(pickle.dumps(env))
    assert equal(rollout(env, 5, 30), rollout(clone, 5, 30))


def test_async_vector_env_with_module_id():
    envs = gym.make_vec("sparus_gym:SparusMSIS-v0", num_envs=2, vectorization_mode="async")
    obs, _ = envs.reset(seed=[1, 2])
    assert obs.shape == (2, 34)
    obs, reward, _terminated, _truncated, _ = envs.step(np.zeros((2, 2), dtype=np.float32))
    assert obs.shape == (2, 34) and reward.shape == (2,)
    envs.close()


def test_sb3_subproc_vec_env():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("sparus_gym:SparusMSIS-v0", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    obs = venv.reset()
    assert obs.shape == (2, 34)
    obs, _rewards, _dones, infos = venv.step(np.zeros((2, 2), dtype=np.float32))
    assert len(infos) == 2 and "is_success" in infos[0]
    venv.close()


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf], [-np.inf, 1.0]])
def test_non_finite_action_raises(bad):
    env = gym.make("SparusMSIS-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN or infinity"):
        env.step(np.array(bad))


def test_out_of_range_actions_are_clipped():
    a, b = gym.make("SparusMSIS-v0").unwrapped, gym.make("SparusMSIS-v0").unwrapped
    a.reset(seed=1)
    b.reset(seed=1)
    for _ in range(10):
        oa = a.step(np.array([5.0, -7.0]))[0]
        ob = b.step(np.array([1.0, -1.0]))[0]
    assert np.array_equal(oa, ob)
    assert np.array_equal(a.sim.prev_action[0], [1.0, -1.0])


def test_wrong_action_shape_raises():
    env = gym.make("SparusMSIS-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))


def test_unknown_config_key_names_the_key_and_the_valid_ones():
    with pytest.raises(ConfigError, match=r"sonar: unknown config key 'rnage' \(valid config keys: .*\brange\b"):
        gym.make("SparusMSIS-v0", sonar={"rnage": 30.0})
    with pytest.raises(ConfigError, match="unknown config key 'speed'"):
        gym.make("SparusMSIS-v0", speed=3)


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"sonar": {"range": -5.0}}, "sonar.range must be a positive"),
        ({"sonar": {"bins": 0}}, "sonar.bins must be an integer >= 2"),
        ({"sonar": {"step": 1.7}}, "does not divide"),
        ({"obs_mode": "pixels"}, "obs_mode must be one of"),
        ({"detector": {"min_height": 300}}, r"detector.min_height must be an integer in \[0, 255\]"),
        ({"sonar": {"range": "far"}}, "sonar.range must be a finite number, got .far."),
        ({"vehicle": "fast"}, "vehicle must be a mapping"),
    ],
)
def test_impossible_config_values_are_rejected(overrides, message):
    with pytest.raises(ConfigError, match=message):
        gym.make("SparusMSIS-v0", **overrides)


def test_config_dict_and_keywords_merge_with_keywords_last():
    env = gym.make("SparusMSIS-v0", config={"sonar": {"range": 30.0, "bins": 60}}, sonar={"bins": 120})
    c = env.unwrapped.config
    assert (c.sonar.range, c.sonar.bins) == (30.0, 120)
    assert env.observation_space.shape == (34,)


def test_info_carries_the_documented_fields():
    env = gym.make("SparusMSIS-v0", map="breakwater")
    _, info = env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([1.0, 0.0]))
    # Every key the env card documents, with the values they must have half a second into the thesis's
    # breakwater: under way, within centimetres of the start pose (the thrusters lag 0.8 s and the
    # 0.1 m/s current acts at once), far from the columns.
    assert set(info) == {"is_success", "collision", "out_of_bounds", "distance_to_goal", "clearance", "cost",
                         "reward_progress", "reward_success", "reward_collision", "reward_out_of_bounds",
                         "reward_time", "reward_proximity", "reward_action_change", "pose", "pose_est", "dvl_lock",
                         "time"}
    assert not (info["is_success"] or info["collision"] or info["out_of_bounds"])
    assert info["dvl_lock"] is True  # no dropouts by default
    m = env.unwrapped.map
    x, y, yaw = info["pose"]
    assert math.hypot(x - m.start.x, y - m.start.y) < 0.2 and abs(yaw - m.start.heading) < 0.1
    assert info["distance_to_goal"] == pytest.approx(math.hypot(m.goal.x - x, m.goal.y - y))
    assert info["pose_est"] == pytest.approx(info["pose"], abs=0.05)  # dead reckoning, 1 % drift
    assert info["time"] == 0.5 and m.name == "breakwater"
    assert 5.0 < info["clearance"] <= 10.0 and info["cost"] == 0.0  # the columns stand 50 m away
    assert set(reward_terms(info)) == {"progress", "success", "collision", "out_of_bounds", "time", "proximity",
                                       "action_change"}
    assert reward == pytest.approx(sum(reward_terms(info).values()))
    assert info["reward_time"] == pytest.approx(-0.05)
    assert info["reward_action_change"] == 0.0  # off by default


def test_action_change_penalty_is_the_squared_change_of_the_action():
    env = gym.make("SparusMSIS-v0", map="breakwater", reward={"action_change": -0.5})
    env.reset(seed=0)  # the previous action starts at zero
    _, _, _, _, info = env.step(np.array([1.0, 0.0]))
    assert info["reward_action_change"] == pytest.approx(-0.5 * 1.0)
    _, _, _, _, info = env.step(np.array([0.5, -1.0]))
    assert info["reward_action_change"] == pytest.approx(-0.5 * (0.25 + 1.0))
    _, _, _, _, info = env.step(np.array([0.5, -3.0]))  # clipped to -1: no change
    assert info["reward_action_change"] == 0.0


def test_reaching_the_goal_terminates_with_success():
    from sparus_gym.maps import Current, Goal, Map, Start

    m = Map("open", (60.0, 20.0), 4.0, Start(5.0, 10.0, 0.0), Goal(25.0, 10.0, 2.0), (), Current(0.0, 0.0))
    env = gym.make("SparusMSIS-v0", navigation={"drift": 0.0})
    env.reset(seed=0, options={"map": m})
    total = 0.0
    for step in range(200):  # noqa: B007 (used after the loop)
        _, reward, terminated, _truncated, info = env.step(np.array([1.0, 0.0]))
        total += reward
        if terminated:
            break
    assert info["is_success"] and not info["collision"]
    assert info["reward_success"] == 50.0
    # Progress adds up to the distance covered: 20 m start-to-goal minus the 2 m radius, about.
    assert 17.0 < total - 50.0 + 0.05 * (step + 1) < 19.5


def drive_off_the_edge(**overrides: Any) -> tuple[float, dict[str, Any]]:
    """The last reward and info of full surge from the start, 5 m inside the map's edge, out of it."""
    from sparus_gym.maps import Current, Goal, Map, Start

    m = Map("edge", (60.0, 20.0), 4.0, Start(5.0, 10.0, 3.1416), Goal(50.0, 10.0, 2.0), (), Current(0.0, 0.0))
    env = gym.make("SparusMSIS-v0", **overrides)
    env.reset(seed=0, options={"map": m})
    for _ in range(100):
        _, reward, terminated, _, info = env.step(np.array([1.0, 0.0]))
        if terminated:
            break
    return float(reward), info


def test_leaving_the_map_ends_the_episode_as_a_failure():
    reward, info = drive_off_the_edge()
    assert info["out_of_bounds"] and not (info["is_success"] or info["collision"])
    # Paid as leaving the area, not as a collision: each term says what happened.
    assert info["reward_out_of_bounds"] == -50.0 and info["reward_collision"] == 0.0
    assert reward == pytest.approx(sum(reward_terms(info).values()))


def test_the_out_of_bounds_penalty_has_its_own_weight():
    _, info = drive_off_the_edge(reward={"out_of_bounds": -7.0, "collision": -100.0})
    assert info["out_of_bounds"] and info["reward_out_of_bounds"] == -7.0 and info["reward_collision"] == 0.0
    with pytest.raises(ConfigError, match=r"reward\.out_of_bounds must be a finite number"):
        gym.make("SparusMSIS-v0", reward={"out_of_bounds": float("nan")})


def test_reset_rejects_unknown_options():
    env = gym.make("SparusMSIS-v0").unwrapped
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(seed=0, options={"mapseed": 3})


def test_map_seed_option_fixes_the_generated_map():
    env = gym.make("SparusMSIS-v0", map="rocks").unwrapped
    env.reset(seed=0, options={"map_seed": 2_000_000_005})
    first = env.map
    env.reset(seed=99, options={"map_seed": 2_000_000_005})
    assert env.map == first
    env.reset(seed=99)
    assert env.map != first


def test_map_weights_set_the_family_shares_of_random_maps():
    from sparus_gym.maps import FAMILIES

    n = 6000
    sim = gym.make("SparusMSIS-v0", map_weights={"columns": 4, "currents": 4, "decoys": 0}).unwrapped.sim
    rng = np.random.default_rng(0)
    drawn = [sim.episode_family(rng) for _ in range(n)]
    # Weights 1, 4, 1, 4, 1, 0 over the families: shares 1/11, 4/11, ..., and none of decoys.
    assert FAMILIES == ("rocks", "columns", "traps", "currents", "clutter", "decoys")
    for family, share in zip(FAMILIES, np.array([1, 4, 1, 4, 1, 0]) / 11, strict=True):
        sigma = math.sqrt(share * (1 - share) / n)
        assert abs(drawn.count(family) / n - share) <= 4 * sigma + 1e-12, family
    env = gym.make("SparusMSIS-v0", map_weights={f: 0 for f in FAMILIES if f != "traps"}).unwrapped
    env.reset(seed=3)
    assert env.map.name.startswith("traps-")
    # Without weights the draw is the uniform integer one of earlier versions: the same families.
    plain = gym.make("SparusMSIS-v0").unwrapped.sim
    a, b = np.random.default_rng(1), np.random.default_rng(1)
    assert [plain.episode_family(a) for _ in range(50)] == [FAMILIES[int(b.integers(6))] for _ in range(50)]


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"map_weights": {"column": 2}}, r"map_weights: unknown family name 'column' \(valid family names: rocks, "),
    ({"map_weights": {"rocks": -1}}, r"map_weights\.rocks must be a finite number >= 0, got -1"),
    ({"map_weights": {"rocks": "2"}}, r"map_weights\.rocks must be a finite number >= 0, got '2'"),
    ({"map_weights": {"rocks": float("nan")}}, r"map_weights\.rocks must be a finite number >= 0"),
    ({"map_weights": dict.fromkeys(("rocks", "columns", "traps", "currents", "clutter", "decoys"), 0)},
     "map_weights leave no family to draw"),
    ({"map": "rocks", "map_weights": {"rocks": 2}}, r"map_weights weigh the families of map='random'; map is 'rocks'"),
])
def test_bad_map_weights_are_rejected_by_name(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        gym.make("SparusMSIS-v0", **kwargs)


def test_generated_maps_are_made_for_the_configured_hull():
    from sparus_gym.maps import generate_map

    env = gym.make("SparusMSIS-v0", map="rocks", vehicle={"diameter": 0.6}).unwrapped
    env.reset(seed=0, options={"map_seed": 4})
    assert env.map == generate_map("rocks", 4, hull_radius=0.3) != generate_map("rocks", 4)
    with pytest.raises(ConfigError, match=r"map_params: ColumnsParams: clearance must be >= the hull radius 0\.3"):
        gym.make("SparusMSIS-v0", vehicle={"diameter": 0.6}, map_params={"columns": {"clearance": 0.25}})


def test_shipped_env_configs_load_by_name_and_make_an_env():
    from sparus_gym.config import load_config
    from sparus_gym.resources import shipped_names

    names = shipped_names("env")
    assert {"thesis", "stress-current", "threshold-detector", "continuous-scan", "image-observation"} <= set(names)
    for name in names:
        config = load_config(name)
        env = gym.make("SparusMSIS-v0", config=config, map="columns")
        env.reset(seed=0)
        env.step(env.action_space.sample())
    assert load_config("thesis").sonar.intensity_model == "thesis"
    assert load_config("stress-current").current.speed == 0.6


def test_bad_env_config_files_name_the_file_and_the_problem(tmp_path):
    from sparus_gym.config import load_config

    bad = tmp_path / "bad.yaml"
    bad.write_text("sonar:\n  range: [1, 2\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: not valid YAML"):
        load_config(bad)
    bad.write_text("sonar:\n  bins: 0\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: sonar\.bins must be an integer"):
        load_config(bad)
    with pytest.raises(ConfigError, match=r"no-such-config.*cannot read env config"):
        load_config("no-such-config")


def test_the_cache_check_covers_every_module_with_kernels_of_the_core():
    # drop_stale_kernels gives up without a word when a listed file cannot be read (a zipped install),
    # so a renamed module left in the list would switch the check off; an unlisted one would escape it.
    from sparus_gym.jit import KERNEL_MODULES

    package = Path(sparus_gym.__file__).parent
    assert all((package / f"{name}.py").is_file() for name in KERNEL_MODULES)
    kernels = re.compile(r"^@(numba\.)?njit\(cache=True", re.MULTILINE)
    found = {p.relative_to(package).with_suffix("").as_posix() for p in package.rglob("*.py")
             if kernels.search(p.read_text())}
    assert set(KERNEL_MODULES) == found


def test_an_edit_to_a_called_kernel_module_is_not_hidden_by_the_cache(tmp_path):
    # numba checks a cached kernel against its own file only: `caller.run` compiles in `callee.gain`, so
    # an edit to callee.py alone would leave the cached `run` returning the old gain.
    import subprocess
    import sys
    import textwrap

    (tmp_path / "caller.py").write_text(textwrap.dedent("""
        from numba import njit
        import callee

        @njit(cache=True)
        def run(x):
            return callee.gain(x)
    """))
    script = textwrap.dedent(f"""
        import sys; sys.path.insert(0, {str(tmp_path)!r})
        from pathlib import Path
        from sparus_gym.jit import drop_stale_kernels
        drop_stale_kernels(Path({str(tmp_path)!r}), ("callee", "caller"))
        import caller
        print(caller.run(1.0))
    """)

    def run_with(gain: float) -> float:
        (tmp_path / "callee.py").write_text(f"from numba import njit\n\n@njit(cache=True)\ndef gain(x):\n"
                                            f"    return {gain} * x\n")
        out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
        return float(out.stdout)

    assert run_with(2.0) == 2.0
    assert list((tmp_path / "__pycache__").glob("caller.run-*.nbi"))  # cached
    assert run_with(3.0) == 3.0  # the edit shows
    assert run_with(3.0) == 3.0  # and the cache is used again (nothing changed)
