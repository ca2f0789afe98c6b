"""Env faults on cue, for the tests of training under faults.

The tests monkeypatch these worker targets over ``sparus_gym.sb3``'s; a spawned worker imports them
from here (``tests`` is on the path), wraps the real target and fails on the step it is told: it
raises, exits with code 3, or is killed by SIGKILL.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable
from itertools import count
from typing import Any

import gymnasium as gym

from sparus_gym import sb3

__all__ = ["MESSAGE", "batched_worker", "fail", "failing_step_wait", "subproc_worker"]

MESSAGE = "injected fault"

# The real targets, taken before any test patches them (a spawned worker imports the module afresh).
_SERVE_BATCH = sb3._worker
_SERVE_ENV = sb3._subproc_worker


def fail(how: str) -> None:
    """Raise ``ValueError(MESSAGE)`` (``raise``), exit with code 3 (``exit``) or die of SIGKILL (``kill``)."""
    if how == "raise":
        raise ValueError(MESSAGE)
    if how == "exit":
        os._exit(3)
    os.kill(os.getpid(), signal.SIGKILL)


def failing_step_wait(after: int, how: str) -> Callable[[sb3.BatchedVecEnv], Any]:
    """``BatchedVecEnv.step_wait`` that fails (see :func:`fail`) on its call number ``after``."""
    calls, step_wait = count(1), sb3.BatchedVecEnv.step_wait

    def step(self: sb3.BatchedVecEnv) -> Any:
        if next(calls) == after:
            fail(how)
        return step_wait(self)

    return step


def batched_worker(remote: Any, num_envs: int, kwargs: dict[str, Any], *, share: int, after: int, how: str) -> None:
    """The batched worker; the one serving ``share`` envs fails on its step ``after`` (0: as it starts)."""
    if num_envs == share and after == 0:
        fail(how)
    if num_envs == share:
        sb3.BatchedVecEnv.step_wait = failing_step_wait(after, how)  # type: ignore[method-assign]
    _SERVE_BATCH(remote, num_envs, kwargs)


class _FailAfter(gym.Wrapper):
    """Fails on step ``after`` if its first reset had ``seed``: SB3 seeds env ``i`` of a run seeded 0 with ``i``."""

    def __init__(self, env: gym.Env, seed: int, after: int, how: str) -> None:
        super().__init__(env)
        self.seed, self.after, self.how = seed, after, how
        self.armed: bool | None = None
        self.steps = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        if self.armed is None:
            self.armed = seed == self.seed
        return super().reset(seed=seed, options=options)

    def step(self, action: Any) -> Any:
        self.steps += 1
        if self.armed and self.steps == self.after:
            fail(self.how)
        return super().step(action)


def subproc_worker(remote: Any, parent_remote: Any, env_fn_wrapper: Any, *, seed: int, after: int, how: str) -> None:
    """The one-env worker; the env first reset with ``seed`` fails on its step ``after``."""
    make = env_fn_wrapper.var
    env_fn_wrapper.var = lambda: _FailAfter(make(), seed, after, how)
    _SERVE_ENV(remote, parent_remote, env_fn_wrapper)
