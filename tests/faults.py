"""Env faults on cue, and Ctrl-C as a terminal sends it, for the tests of training under faults.

The tests monkeypatch these worker targets over ``sparus_gym.training.sb3``'s; a spawned worker imports them
from here (``tests`` is on the path), wraps the real target and fails on the step it is told: it
raises, exits with code 3, or is killed by SIGKILL. :func:`interrupt` runs the ``sparus-gym``
command and sends SIGINT to its whole process group at a moment the test chooses.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from contextlib import suppress
from itertools import count
from pathlib import Path
from typing import Any

import gymnasium as gym

from sparus_gym.training import sb3

__all__ = ["MESSAGE", "batched_worker", "fail", "failing_step_wait", "interrupt", "subproc_worker", "workers_of"]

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


def _processes() -> list[tuple[int, int, int, bytes]]:
    """(pid, parent pid, process group, command line) of every process."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            with suppress(OSError):  # gone meanwhile
                # The command name, in parentheses, may hold spaces: the fields come after its last ")".
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
                found.append((int(entry.name), int(fields[1]), int(fields[2]), (entry / "cmdline").read_bytes()))
    return found


def workers_of(pid: int) -> list[int]:
    """The worker processes that process ``pid`` has started with multiprocessing's spawn."""
    return [p for p, parent, _, command in _processes() if parent == pid and b"--multiprocessing-fork" in command]


def interrupt(args: list[str], ready: Callable[[int], bool], timeout: float = 120.0) -> tuple[int, str]:
    """Run ``sparus-gym *args`` in a process group of its own, as a terminal runs a command, and once
    ``ready(pid)`` send SIGINT to the whole group, as a terminal's Ctrl-C does. Return its exit status
    and its output (stdout and stderr together), after checking that it left no process running."""
    script = shutil.which("sparus-gym", path=str(Path(sys.executable).parent))
    assert script is not None, "the sparus-gym console script is not installed beside this Python"
    # A background shell may start us with SIGINT ignored; a terminal's Ctrl-C would not be.
    proc = subprocess.Popen([script, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + timeout
        while not ready(proc.pid):
            assert proc.poll() is None, f"sparus-gym ended before the moment to interrupt it:\n{proc.communicate()[0]}"
            assert time.monotonic() < deadline, "the moment to interrupt sparus-gym never came"
            time.sleep(0.005)
        os.killpg(proc.pid, signal.SIGINT)
        out = proc.communicate(timeout=timeout)[0]
        # The resource tracker ends once the main process has: give it a moment.
        while [p for p, _, group, _ in _processes() if group == proc.pid] and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [command for _, _, group, command in _processes() if group == proc.pid]
        assert not left, f"processes left running: {left}"
        return proc.returncode, out
    except BaseException:
        with suppress(ProcessLookupError):  # whatever a failed check left running
            os.killpg(proc.pid, signal.SIGKILL)
        if proc.returncode is None:
            proc.communicate()
        raise
