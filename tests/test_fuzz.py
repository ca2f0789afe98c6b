"""Property-based tests: malformed input raises the project's own error, naming the file and the key.

The default profile runs a few hundred examples per property; ``HYPOTHESIS_PROFILE=slow`` many more.
"""

from __future__ import annotations

import copy
import math
import os
from pathlib import Path
from typing import Any

import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis", reason="property tests need hypothesis (pip install '.[test]')")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from sparus_gym.maps import MapError, load_map, map_from_dict, map_to_dict, shipped_map  # noqa: E402

settings.register_profile("default", max_examples=300, deadline=None,
                          suppress_health_check=[HealthCheck.function_scoped_fixture])
settings.register_profile("slow", max_examples=5000, deadline=None,
                          suppress_health_check=[HealthCheck.function_scoped_fixture])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

#: Values that are wrong almost anywhere: containers where scalars belong and the reverse, non-finite
#: and absurd numbers, wrong scalar types.
JUNK = st.sampled_from([None, True, "text", "", [], [1, 2, 3], {}, {"a": 1}, math.nan, math.inf, -math.inf,
                        1e308, -1e308, 0, -1, 10**30, [[0, 0], [1, 1]], [math.nan, 1.0]])


def paths_of(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path (keys and indices) into a nested structure of dicts and lists."""
    out = [prefix]
    if isinstance(value, dict):
        for k, v in value.items():
            out += paths_of(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += paths_of(v, (*prefix, i))
    return out


@st.composite
def mutated(draw: st.DrawFn, base: dict[str, Any]) -> tuple[dict[str, Any], str, tuple[Any, ...]]:
    """``base`` with one structural mutation at a random place: a key removed, a value replaced by
    junk, or an unknown key added. Returns the mutant, what was done and where."""
    data = copy.deepcopy(base)
    where = draw(st.sampled_from(paths_of(data)[1:]))
    kind = draw(st.sampled_from(["remove", "replace", "add"]))
    parent = data
    for key in where[:-1]:
        parent = parent[key]
    last = where[-1]
    if kind == "remove":
        del parent[last]
    elif kind == "replace":
        parent[last] = draw(JUNK)
    elif isinstance(parent, dict):
        parent["surplus_key"] = 1
    else:
        parent.append(draw(JUNK))
    return data, kind, where


def load_mutant(case: tuple[dict[str, Any], str, tuple[Any, ...]], folder: Path, load: Any, error: type[Exception],
                keys: list[str]) -> Any:
    """Write the mutant to a file in ``folder`` and ``load`` it: the loaded object, or None when it raised
    ``error`` naming the file and one of ``keys`` (any message will do for a removed key)."""
    data, kind, _ = case
    path = folder / "mutant.yaml"
    path.write_text(yaml.safe_dump(data, allow_unicode=True))
    try:
        return load(path)
    except error as exc:
        message = str(exc)
        assert str(path) in message
        assert any(k in message for k in keys) or kind == "remove", message
        return None


BASE_MAP = map_to_dict(shipped_map("breakwater"))
# A map with every kind of field: a polygon obstacle and a current, as well as circles.
BASE_MAP["obstacles"].append({"shape": "polygon", "points": [[40, 20], [43, 21], [42, 24], [39, 23]], "height": 6.0})
BASE_MAP.setdefault("current", {"speed": 0.2, "direction": 90.0})


@given(case=mutated(BASE_MAP))
def test_a_mutated_map_loads_or_raises_map_error_naming_the_file(case, tmp_path_factory) -> None:
    # The field the mutation hit, or the section or list holding it.
    keys = [str(k) for k in (*case[2], "surplus_key")]
    m = load_mutant(case, tmp_path_factory.mktemp("maps"), load_map, MapError, keys)
    if m is not None:  # what loads is a valid map: it survives a round trip
        assert map_from_dict(map_to_dict(m)) == m


# -- env config -------------------------------------------------------------------------------------

from sparus_gym.config import ConfigError, config_to_dict, load_config, make_config  # noqa: E402

BASE_CONFIG = config_to_dict(make_config())


@given(case=mutated(BASE_CONFIG))
def test_a_mutated_env_config_builds_or_raises_config_error_naming_the_key(case, tmp_path_factory) -> None:
    keys = [k for k in case[2] if isinstance(k, str)]
    config = load_mutant(case, tmp_path_factory.mktemp("configs"), load_config, ConfigError, keys)
    if config is not None:
        assert make_config(config_to_dict(config)) == config


# -- baselines' parameter files ---------------------------------------------------------------------

from sparus_gym.baselines import BASELINES, baseline_params  # noqa: E402

PARAMETERISED = [name for name in sorted(BASELINES) if baseline_params(name)]


@pytest.mark.parametrize("name", PARAMETERISED)
@given(data=st.data())
def test_mutated_baseline_parameters_build_or_raise_value_error_naming_the_parameter(name, data) -> None:
    params, _, where = data.draw(mutated(baseline_params(name)))
    try:
        BASELINES[name](**params)
    except ValueError as exc:
        # The baseline, and the parameter (an added or removed key is named as unknown or missing).
        message = str(exc)
        assert name.split("-")[0] in message and (str(where[0]) in message or "surplus_key" in message), message


# -- actions ----------------------------------------------------------------------------------------

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

ENV = gym.make("SparusMSIS-v0")
ENV.reset(seed=0)

ACTIONS = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=0, max_size=4),
    st.lists(st.lists(st.floats(-2, 2), min_size=2, max_size=2), min_size=1, max_size=2),
    st.sampled_from([None, "left", {"surge": 1.0}, np.zeros((2,), dtype=np.int64), np.zeros((2,), dtype=np.float16),
                     np.array([1e300, -1e300]), np.array([True, False])]),
)


@given(action=ACTIONS)
def test_any_action_steps_clipped_or_raises_value_error_saying_why(action) -> None:
    arr = None
    try:
        arr = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        pass
    valid = arr is not None and arr.shape == (2,) and bool(np.isfinite(arr).all())
    try:
        obs, reward, terminated, truncated, _ = ENV.step(action)
    except ValueError as exc:
        assert not valid and "action" in str(exc), str(exc)
        return
    assert valid, f"accepted {action!r}"
    assert ENV.observation_space.contains(obs) and math.isfinite(reward)
    if terminated or truncated:
        ENV.reset()


# -- training configs -------------------------------------------------------------------------------

from sparus_gym.training.config import TrainingError, load_train_config  # noqa: E402

BASE_TRAIN = load_train_config("mixed-bc").to_dict()  # with a pretrain section


@given(case=mutated(BASE_TRAIN))
def test_a_mutated_training_config_loads_or_raises_training_error_naming_the_key(case, tmp_path_factory) -> None:
    keys = [k for k in case[2] if isinstance(k, str)]
    folder = tmp_path_factory.mktemp("train")
    cfg = load_mutant(case, folder, load_train_config, TrainingError, keys)
    if cfg is not None:  # what loads is what was written: it survives a round trip
        assert load_train_config(folder / "mutant.yaml").to_dict() == cfg.to_dict()


# -- search spaces of sweeps ------------------------------------------------------------------------

from sparus_gym.resources import shipped_file  # noqa: E402
from sparus_gym.training.sweeps import TuneError, load_sweep  # noqa: E402

BASE_SWEEP = yaml.safe_load(shipped_file("tune", "mixed").read_text())  # type: ignore[union-attr]


@given(case=mutated(BASE_SWEEP))
def test_a_mutated_search_space_loads_or_raises_tune_error_naming_the_key(case, tmp_path_factory) -> None:
    keys = [k for k in case[2] if isinstance(k, str)]
    folder = tmp_path_factory.mktemp("tune")
    loaded = load_mutant(case, folder, load_sweep, TuneError, keys)
    if loaded is not None:  # what loads is what was written
        assert load_sweep(folder / "mutant.yaml")[0] == loaded[0]
