"""The one stepping path of a batch of SparusMSIS-v0 envs on a simulation core, and the infos it reports.

:class:`Batch` steps the envs, tells which episodes ended, builds their infos before anything else
changes the core, and restarts the ended envs. The native vector env, the SB3 adapters, the batched
evaluation and the imitation's collection all step through it; they differ only in when an ended env
starts over and what they report of it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium.utils import seeding

from sparus_gym.envs.simulation import REWARD_TERMS, Simulation, StepResult

__all__ = ["REWARD_KEYS", "Batch", "Restart", "Step", "info_columns", "step_infos"]

#: The info keys of the reward's terms, in the order of ``REWARD_TERMS``.
REWARD_KEYS = tuple(f"reward_{term}" for term in REWARD_TERMS)


@dataclass(slots=True)
class Step:
    """One step of a batch, as it was before any ended env was restarted."""

    result: StepResult
    ended: np.ndarray  # the envs whose episode ended at this step (never one that did not step)
    infos: dict[str, np.ndarray]  # every env's info, key by key as arrays over the envs (copies)
    final_obs: Any = None  # every env's observation, when the step was asked to keep it
    obs: Any = None  # every env's observation once the ended envs were restarted

    def info_rows(self, rows: list[int] | None = None) -> list[dict[str, Any]]:
        """The info dicts of envs ``rows`` (all if None), in the single env's types."""
        return _rows_of(self.infos, rows)


#: What restarts env ``i`` whose episode ended at a :class:`Step` (it may leave it ended).
Restart = Callable[[int, Step], None]


class Batch:
    """The envs of ``sim``, each drawing from its own generator, stepped together.

    Env ``i`` reset with seed ``s`` follows exactly the trajectory of ``gym.make("SparusMSIS-v0")``
    reset with seed ``s`` under the same actions: it draws from its own generator in the same order.
    """

    def __init__(self, sim: Simulation) -> None:
        self.sim = sim
        self.n = sim.n
        self.rngs: list[np.random.Generator | None] = [None] * sim.n
        #: The envs whose episode has ended and that have not been reset since.
        self.ended = np.zeros(sim.n, dtype=np.bool_)

    def reset(self, i: int, seed: int | None = None, options: dict[str, Any] | None = None) -> None:
        """Start a new episode in env ``i`` as ``SparusMSISEnv.reset(seed=seed)`` does: a new generator
        only when seeded (or on its first reset), else the one it has."""
        if seed is not None or self.rngs[i] is None:
            self.rngs[i], _ = seeding.np_random(seed)
        self.sim.reset(i, self.rngs[i], options)  # type: ignore[arg-type]
        self.ended[i] = False

    def restart(self, i: int, step: Step | None = None) -> None:
        """The plain restart: a new episode in env ``i`` from its own generator, without options."""
        self.reset(i)

    def restart_ended(self) -> np.ndarray:
        """Reset every env whose episode has ended, before a step that they then sit out (Gymnasium's
        next-step autoreset); the mask of those reset."""
        ended = self.ended.copy()
        for i in np.flatnonzero(ended).tolist():
            self.restart(i)
        return ended

    def step(
        self,
        actions: np.ndarray,
        live: np.ndarray | None = None,
        end: np.ndarray | None = None,
        restart: Restart | None = None,
        final_obs: bool = False,
    ) -> Step:
        """Advance the ``live`` envs (all if None) one step under ``actions`` (n, 2), already checked
        and clipped (``check_actions``).

        An episode ends on termination or truncation, or where ``end`` says (a caller's own reason:
        an expert that gave up). The step's infos, and with ``final_obs`` its observations, are taken
        first; then ``restart(i, step)`` for each env that ended (None: they stay ended until
        reset), and ``Step.obs`` is observed after.
        """
        sim = self.sim
        result = sim.step(actions, live)
        ended = result.terminated | result.truncated
        if end is not None:
            ended |= end
        if live is not None:
            ended &= live
        self.ended |= ended
        step = Step(result, ended, self.infos(result))
        if final_obs:
            step.final_obs = sim.observe()
        restarted = restart is not None and bool(ended.any())
        if restart is not None:
            for i in np.flatnonzero(ended).tolist():
                restart(i, step)
        step.obs = sim.observe() if step.final_obs is None or restarted else step.final_obs
        return step

    def infos(self, result: StepResult | None = None) -> dict[str, np.ndarray]:
        """Every env's info, key by key as arrays over the envs, after a reset when ``result`` is None;
        copies, which a later step or reset leaves as they are."""
        return {key: value.copy() for key, value in info_columns(self.sim, result).items()}

    def info_rows(self, result: StepResult | None = None, rows: list[int] | None = None) -> list[dict[str, Any]]:
        """The info dicts of envs ``rows`` (all if None), after a reset when ``result`` is None."""
        return step_infos(self.sim, result, rows)

    def poses(self) -> np.ndarray:
        """Every env's true pose (n, 3): x, y [m] and yaw [rad], counter-clockwise from +x."""
        return _poses(self.sim)


def info_columns(sim: Simulation, result: StepResult | None) -> dict[str, np.ndarray]:
    """Every info key as an array over the envs, after a reset when ``result`` is None; some are the
    simulation's own arrays, so copy them (or convert them, as :func:`step_infos` does) before they leave.

    The one schema of the single env, the native vector env and the SB3 adapters: numbers and (3,)
    float64 poses only, the same keys at reset as at every step, which is what Gymnasium's and
    TorchRL's vector envs need to batch them into plain arrays (strings and nested dicts defeat TorchRL).
    """
    if result is None:
        no = np.zeros(sim.n, dtype=np.bool_)
        flags = (no, no, no)
        terms = np.zeros((sim.n, len(REWARD_TERMS)))
    else:
        flags = (result.success, result.collision, result.out_of_bounds)
        terms = result.terms
    clearance = sim.clearance
    info: dict[str, np.ndarray] = dict(zip(("is_success", "collision", "out_of_bounds"), flags, strict=True))
    info["distance_to_goal"] = sim.goal_distance
    info["clearance"] = clearance
    info["cost"] = (clearance < sim.config.reward.safety_distance).astype(np.float64)
    info.update(zip(REWARD_KEYS, terms.T, strict=True))
    info["pose"] = _poses(sim)
    info["pose_est"] = sim.nav.estimate
    info["dvl_lock"] = sim.nav.lock
    info["time"] = sim.time
    return info


def step_infos(sim: Simulation, result: StepResult | None, rows: list[int] | None = None) -> list[dict[str, Any]]:
    """The info dicts of envs ``rows`` (all if None), after a reset when ``result`` is None: Python
    bools and floats, and the poses as float64 arrays of shape (3,).

    Built from whole arrays at once: a batch of 64 envs asks for 64 of them every step.
    """
    return _rows_of(info_columns(sim, result), rows)


def _rows_of(columns: dict[str, np.ndarray], rows: list[int] | None) -> list[dict[str, Any]]:
    """Info columns as one dict per env of ``rows`` (all if None)."""
    if rows is None:
        values = [list(v.copy()) if v.ndim == 2 else v.tolist() for v in columns.values()]
    else:
        values = [list(v[rows]) if v.ndim == 2 else v[rows].tolist() for v in columns.values()]
    return [dict(zip(columns, row, strict=True)) for row in zip(*values, strict=True)]


def _poses(sim: Simulation) -> np.ndarray:
    """The true poses (n, 3), filled column by column: ``np.stack`` costs more than the rest of an info."""
    world = sim.world
    pose = np.empty((sim.n, 3))
    pose[:, 0], pose[:, 1], pose[:, 2] = world.x, world.y, world.yaw
    return pose
