"""The package's layers import one way: `lint-imports` with the contracts of pyproject.toml.

import-linter reads a package from its folder, and an editable install maps ``baselines/`` and
``agents/`` into ``sparus_gym`` from outside it, so the check runs on a copy laid out as a wheel installs.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SOURCES = shutil.ignore_patterns("__pycache__", "*.zip", "*.pkl", "*.md", "*.json", "*.yaml")


def installed_layout(tmp: Path) -> Path:
    """The package's Python files under ``tmp`` as a wheel lays them out; returns ``tmp``."""
    shutil.copytree(ROOT / "sparus_gym", tmp / "sparus_gym", ignore=SOURCES)
    for folder in ("baselines", "agents"):
        shutil.copytree(ROOT / folder, tmp / "sparus_gym" / folder, ignore=SOURCES)
    return tmp


def lint(tmp: Path) -> subprocess.CompletedProcess[str]:
    lint_imports = Path(sys.executable).with_name("lint-imports")
    return subprocess.run([str(lint_imports), "--config", str(ROOT / "pyproject.toml"), "--no-cache"],
                          cwd=tmp, env={"PYTHONPATH": str(tmp), "PATH": ""}, capture_output=True, text=True)


def test_every_layer_imports_only_the_layers_below_it(tmp_path):
    out = lint(installed_layout(tmp_path))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "2 kept, 0 broken" in out.stdout


def test_an_import_from_a_lower_layer_upwards_breaks_the_contract(tmp_path):
    # The check must be able to fail: the sonar importing the evaluation is reported.
    tree = installed_layout(tmp_path)
    sonar = tree / "sparus_gym" / "sim" / "sonar.py"
    sonar.write_text(sonar.read_text() + "\nfrom sparus_gym.evaluation import metrics  # noqa: E402\n")
    out = lint(tree)
    assert out.returncode == 1
    assert "sparus_gym.sim.sonar -> sparus_gym.evaluation.metrics" in out.stdout


@pytest.mark.parametrize("folder", ["baselines", "agents"])
def test_the_copy_holds_the_folders_an_editable_install_maps_in(tmp_path, folder):
    tree = installed_layout(tmp_path)
    assert (tree / "sparus_gym" / folder / "__init__.py").is_file()
