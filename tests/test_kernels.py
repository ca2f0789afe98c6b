"""The compiled kernels take their components' state as bundles: few parameters, the components' own arrays."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np

from sparus_gym.config import CurrentConfig, NavigationConfig, VehicleConfig
from sparus_gym.maps import Circle, Goal, Map, Start
from sparus_gym.sim.current import OceanCurrent
from sparus_gym.sim.navigation import DeadReckoning
from sparus_gym.sim.raycast import ObstacleBatch, ObstacleSet
from sparus_gym.sim.vehicle import SparusII
from sparus_gym.sim.world import World

PACKAGE = Path(__file__).resolve().parent.parent / "sparus_gym"
#: The most parameters a compiled function of the package takes.
MOST_PARAMETERS = 10


def compiled_functions() -> list[tuple[str, int]]:
    """Every ``@njit`` function of the package: where, and how many parameters it takes."""
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef) and any("njit" in ast.unparse(d) for d in node.decorator_list):
                a = node.args
                count = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
                out.append((f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name}", count))
    return out


def test_no_compiled_function_takes_more_than_ten_parameters():
    functions = compiled_functions()
    assert len(functions) > 50 and any(name.endswith(" _physics") for name, _ in functions)
    assert [(name, n) for name, n in functions if n > MOST_PARAMETERS] == []


def test_each_component_exposes_its_own_arrays_as_its_state():
    vehicle, world = SparusII(VehicleConfig(), 3), World(VehicleConfig(), 3)
    nav, flow = DeadReckoning(NavigationConfig(), 3), OceanCurrent(CurrentConfig(), 3)
    for component in (vehicle, world, nav, flow):
        for name, value in component.state._asdict().items():
            assert getattr(component, name) is value, (type(component).__name__, name)
    # The navigator's columns stay views of its estimate and velocity.
    nav.reset(1, (1.0, 2.0, 0.5), np.random.default_rng(0))
    assert nav.state.x[1] == nav.estimate[1, 0] == 1.0


def test_the_obstacle_bundle_follows_the_arrays_when_they_grow():
    batch = ObstacleBatch(2)
    many = Map(name="many", size=(100.0, 100.0), altitude=2.0, start=Start(1.0, 1.0, 0.0), goal=Goal(99.0, 99.0, 2.0),
               obstacles=tuple(Circle(5.0 + 4 * k, 50.0, 1.0, 3.0) for k in range(20)))
    batch.set(1, ObstacleSet(many, 0.115))
    for name, value in batch.arrays._asdict().items():
        assert getattr(batch, "count" if name == "n_elem" else name) is value, name
    assert batch.arrays.n_elem[1] == 20 and batch.arrays.kind.shape[1] >= 20
