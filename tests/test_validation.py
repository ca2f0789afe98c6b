"""The shared check of unknown and missing keys."""

from __future__ import annotations

import pytest

from sparus_gym.checks import check_keys
from sparus_gym.config import ConfigError


def test_check_keys_names_the_place_the_keys_and_the_valid_ones() -> None:
    check_keys({"a": 1}, ("a", "b"), required=("a",))
    with pytest.raises(ValueError, match=r"^unknown key 'c' \(valid keys: a, b\)$"):
        check_keys({"a": 1, "c": 2}, ("a", "b"))
    with pytest.raises(ConfigError, match=r"^sonar: unknown config keys 'c', 'd' \(valid config keys: a, b\)$"):
        check_keys(["c", "a", "d"], ("a", "b"), where="sonar", what="config key", error=ConfigError)
    both = r"^dwa: unknown parameter 'c' \(valid parameters: a, b\); missing parameter 'b'$"
    with pytest.raises(ValueError, match=both):
        check_keys({"a": 1, "c": 2}, ("a", "b"), where="dwa", what="parameter", required=("a", "b"))
    with pytest.raises(ValueError, match=r"^missing keys 'a', 'b'$"):
        check_keys({}, ("a", "b"), required=("a", "b"))


def test_merged_patches_nested_mappings_key_by_key_but_replaces_those_kept_whole():
    from sparus_gym.checks import merged

    base = {"sonar": {"range": 50.0, "bins": 200}, "map": {"name": "a", "size": [1, 2]}, "seed": 1}
    out = merged(base, {"sonar": {"range": 30.0}, "map": {"name": "b"}, "seed": 2}, whole={"map"})
    assert out == {"sonar": {"range": 30.0, "bins": 200}, "map": {"name": "b"}, "seed": 2}
    assert base["sonar"]["range"] == 50.0  # the base is left as it was
