"""The condition presets (``sparus_gym.conditions``): every one loads, validates and steps; the levels grow in
severity; a factor left off draws nothing; the batch follows the single env under conditions too."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from trajectories import equal

import sparus_gym  # noqa: F401  (registers the env)
from sparus_gym import conditions
from sparus_gym.checks import merged
from sparus_gym.config import ConfigError, EnvConfig, load_config, make_config
from sparus_gym.envs.sparus_msis import SparusMSISEnv, row_of
from sparus_gym.maps import Current, Goal, Map, Start, generate_map
from sparus_gym.resources import shipped_names

ROOT = Path(__file__).resolve().parent.parent
CELLS = [(f, level) for f in conditions.FACTORS for level in conditions.LEVELS if level > 0]


def resolved(factor: str, level: int) -> EnvConfig:
    return make_config(conditions.preset(factor, level))


def test_the_api_names_the_factors_and_levels():
    assert conditions.FACTORS == ("current", "navigation", "sonar")
    assert conditions.LEVELS == (0, 1, 2, 3, 4, 5)
    assert conditions.preset_name("current", 3) == "current-3"
    assert sorted(shipped_names("conditions")) == sorted(conditions.preset_name(f, lv) for f, lv in CELLS)


@pytest.mark.parametrize("factor", conditions.FACTORS)
def test_level_zero_is_the_env_as_configured(factor):
    assert conditions.preset(factor, 0) == {}
    assert make_config(conditions.preset(factor, 0)) == EnvConfig()


@pytest.mark.parametrize("factor, level", CELLS)
def test_every_preset_loads_validates_and_steps(factor, level):
    overlay = conditions.preset(factor, level)
    assert list(overlay) == [factor] and overlay[factor]  # one section, the factor's own
    config = make_config(overlay)
    # The same config by name (load_config, --env-config) and from the file's path.
    name = conditions.preset_name(factor, level)
    assert load_config(name) == config == load_config(ROOT / "configs" / "conditions" / f"{name}.yaml")
    header = (ROOT / "configs" / "conditions" / f"{name}.yaml").read_text().split(f"\n{factor}:\n")[0]
    assert "Level 0, the env's default" in header and "Sources" in header and "[" in header
    env = SparusMSISEnv(config=config, obs_mode="dict", map="currents" if factor == "current" else "rocks")
    obs, info = env.reset(seed=level)
    assert env.observation_space.contains(obs)
    for _ in range(4):
        obs, reward, terminated, _, info = env.step(np.array([0.8, 0.1]))
        assert env.observation_space.contains(obs) and math.isfinite(reward)
        assert obs["dvl_lock"][0] == float(info["dvl_lock"])
        if terminated:
            obs, info = env.reset()


def test_a_preset_is_a_new_mapping_each_call():
    first = conditions.preset("sonar", 2)
    first["sonar"]["spurious_rate"] = 0.9
    assert conditions.preset("sonar", 2)["sonar"]["spurious_rate"] == 0.01


@pytest.mark.parametrize("factor, level, message", [
    ("weather", 1, r"unknown condition factor 'weather'; the factors are current, navigation, sonar"),
    ("sonar", 6, r"condition level must be one of 0, 1, 2, 3, 4, 5, got 6"),
    ("sonar", -1, r"must be one of 0, 1, 2, 3, 4, 5"),
    ("sonar", True, r"must be one of 0, 1, 2, 3, 4, 5, got True"),
    ("sonar", "3", r"must be one of 0, 1, 2, 3, 4, 5, got '3'"),
])
def test_a_bad_factor_or_level_names_the_valid_ones(factor, level, message):
    with pytest.raises(ConfigError, match=message):
        conditions.preset(factor, level)
    with pytest.raises(ConfigError, match=message):
        conditions.preset_name(factor, level)


def _series(factor: str, field: str) -> list[float]:
    return [getattr(getattr(resolved(factor, level), factor), field) for level in conditions.LEVELS]


def _increasing(values: list[float]) -> bool:
    return all(a < b for a, b in itertools.pairwise(values))


@pytest.mark.parametrize("factor, field, sense", [
    ("current", "extra_speed", 1), ("current", "speed_sigma", 1), ("current", "direction_sigma", 1),
    ("current", "veer_rate", 1), ("current", "time_constant", -1),
    ("navigation", "drift", 1), ("navigation", "dropout_fraction", 1), ("navigation", "dropout_length", 1),
    ("sonar", "speckle_looks", -1), ("sonar", "noise_level", 1), ("sonar", "spurious_rate", 1),
])
def test_every_level_is_harder_than_the_one_below_from_the_defaults_up(factor, field, sense):
    values = _series(factor, field)
    if field == "dropout_length":  # the default has no dropouts, so no length to compare with
        values = values[1:]
    assert _increasing([sense * v for v in values]), values


def test_the_currents_variation_carries_a_vehicle_farther_at_every_level():
    # A faster variation alone would move the vehicle less: the displacement it gives over a long time
    # has variance 2 sigma² tau t, which grows with the level too.
    speed, tau = _series("current", "speed_sigma"), _series("current", "time_constant")
    assert _increasing([s * s * t for s, t in zip(speed, tau, strict=True)])


def test_level_five_stays_physically_possible_for_the_vehicle():
    vehicle = EnvConfig().vehicle
    # On a map without a current of its own (0.1 m/s) the mean stays at or under the COLA2 cruise of
    # 0.5 m/s; the currents family's 0.6 m/s reaches the top set-point, no more.
    assert 0.1 + resolved("current", 5).current.extra_speed <= 0.5 + 1e-9
    assert 0.6 + resolved("current", 5).current.extra_speed <= vehicle.max_surge + 1e-9
    assert resolved("navigation", 5).navigation.dropout_fraction <= 0.2
    assert resolved("sonar", 5).sonar.noise_level <= EnvConfig().sonar.noise_level + 20


def _open_water(current: Current | None) -> Map:
    return Map(name="open", size=(200.0, 100.0), altitude=4.0, start=Start(20.0, 50.0, 0.0),
               goal=Goal(190.0, 50.0, 2.0), obstacles=(), current=current)


@pytest.mark.parametrize("level", [1, 3, 5])
def test_the_currents_level_adds_to_the_maps_mean_so_currents_maps_stay_harder(level):
    extra = resolved("current", level).current.extra_speed
    env = SparusMSISEnv(config=conditions.preset("current", level))
    currents = generate_map("currents", 2_000_000_001)
    assert currents.current is not None
    env.reset(seed=0, options={"map": currents})
    assert env.sim.current.mean_speed[0] == pytest.approx(currents.current.speed + extra, abs=1e-12)
    env.reset(seed=0, options={"map": _open_water(None)})  # no current of its own: 0.1 m/s
    assert env.sim.current.mean_speed[0] == pytest.approx(0.1 + extra, abs=1e-12)
    assert currents.current.speed + extra > 0.1 + extra


@pytest.mark.parametrize("knob", [{"sonar": {"spurious_rate": 1e-300}},
                                  {"navigation": {"dropout_fraction": 1e-300}},
                                  {"current": {"veer_rate": 1e-300}}])
def test_a_factor_on_draws_from_its_own_stream_and_leaves_the_others_as_they_were(knob):
    # A knob switched on but too weak to act: the episode is the default's to the last bit, so its draws
    # come from a stream of their own, and the same holds for any factor left off.
    plain, on = SparusMSISEnv(obs_mode="dict"), SparusMSISEnv(obs_mode="dict", **knob)
    assert on.sim._conditions and not plain.sim._conditions
    first = plain.reset(seed=5), on.reset(seed=5)
    assert equal(first[0], first[1])
    rng = np.random.default_rng(0)
    for _ in range(12):
        action = rng.uniform(-1, 1, 2)
        assert equal(plain.step(action), on.step(action))


def test_batch_rows_follow_single_envs_under_every_factor_at_level_five():
    config: dict = {}
    for factor in conditions.FACTORS:
        config = merged(config, conditions.preset(factor, 5))
    venv = gym.make_vec("SparusMSIS-v0", num_envs=2, obs_mode="dict", max_episode_steps=15, config=config)
    obs, infos = venv.reset(seed=4)
    singles = [gym.make("SparusMSIS-v0", obs_mode="dict", max_episode_steps=15, config=config) for _ in range(2)]
    firsts = [env.reset(seed=4 + i) for i, env in enumerate(singles)]
    for i, (o, _) in enumerate(firsts):
        assert equal(row_of(obs, i), o)
    rng = np.random.default_rng(3)
    for _ in range(12):
        actions = np.column_stack([rng.uniform(0.5, 1.0, 2), rng.uniform(-1, 1, 2)])
        obs, reward, _, _, infos = venv.step(actions)
        for i, env in enumerate(singles):
            o, r, terminated, truncated, info = env.step(actions[i])
            assert equal(row_of(obs, i), o) and reward[i] == r and infos["dvl_lock"][i] == info["dvl_lock"]
            if terminated or truncated:
                return  # the rows part ways at the next-step reset; enough has been compared


@pytest.mark.parametrize("overrides, message", [
    ({"current": {"extra_speed": -0.1}}, r"current\.extra_speed must be a non-negative finite number, got -0\.1"),
    ({"current": {"veer_rate": float("inf")}}, r"current\.veer_rate must be a finite number, got inf"),
    ({"navigation": {"dropout_fraction": 1.0}}, r"navigation\.dropout_fraction must be a number in \[0, 1\), got 1\.0"),
    ({"navigation": {"dropout_fraction": -0.01}}, r"navigation\.dropout_fraction must be a number in \[0, 1\)"),
    ({"navigation": {"dropout_length": 0.0}}, r"navigation\.dropout_length must be a positive finite number"),
    ({"sonar": {"spurious_rate": 1.5}}, r"sonar\.spurious_rate must be a number in \[0, 1\], got 1\.5"),
    ({"sonar": {"spurious_strength": float("nan")}}, r"sonar\.spurious_strength must be a finite number"),
    ({"sonar": {"spurious_length": -1.0}}, r"sonar\.spurious_length must be a positive finite number"),
    ({"sonar": {"spurious_length": 49.5}}, r"sonar\.spurious_length \(49\.5 m\) must fit between sonar\.range_min"),
])
def test_impossible_condition_values_are_rejected_by_name(overrides, message):
    with pytest.raises(ConfigError, match=message):
        make_config(overrides)


def test_the_new_knobs_default_to_off():
    c = EnvConfig()
    assert (c.current.extra_speed, c.current.veer_rate, c.navigation.dropout_fraction, c.sonar.spurious_rate) == (
        0.0, 0.0, 0.0, 0.0)
    assert not SparusMSISEnv().sim._conditions
