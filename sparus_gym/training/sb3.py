"""SparusMSIS-v0 batches as stable-baselines3 ``VecEnv``s (SB3 does not take a Gymnasium ``VectorEnv``).

:class:`BatchedVecEnv` runs ``n`` envs on one simulation core in this process;
:class:`BatchedSubprocVecEnv` splits them over worker processes, each stepping its share of the
batch, so the simulation uses several cores. Both follow SB3's conventions: an ended env is reset
within the step and its next episode's first observation returned, with ``terminal_observation``
and ``TimeLimit.truncated`` in its info. Env ``i`` behaves exactly like ``gym.make("SparusMSIS-v0")``
seeded with ``seed + i`` (``VecEnv.seed``), however the batch is split.

A worker that raises or dies is an :class:`EnvWorkerError` naming it and the cause, never a hang or a
bare ``EOFError``: in :class:`BatchedSubprocVecEnv`, in :class:`ReportingSubprocVecEnv` (SB3's
``SubprocVecEnv``, one process per env) and, for envs stepped in this process, through
:class:`InProcessFaults`.

The workers of both leave Ctrl-C to the main process (it saves a checkpoint, then stops them), from the
moment they start: a terminal sends SIGINT to the whole process group, and a worker still importing
numpy or torch would otherwise print a traceback of its own. A Ctrl-C while the workers start or
before they first answer stops the ones started and raises ``KeyboardInterrupt`` in the main process.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
import traceback
from collections.abc import Callable, Sequence
from contextlib import suppress
from dataclasses import dataclass
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import SubprocVecEnv
from stable_baselines3.common.vec_env.base_vec_env import (
    CloudpickleWrapper,
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
    VecEnvWrapper,
)

from sparus_gym import MAX_EPISODE_STEPS
from sparus_gym.envs import warm_up
from sparus_gym.envs.sparus_msis import SparusMSISEnv, check_actions, row_of
from sparus_gym.envs.vector import SparusMSISVectorEnv
from sparus_gym.workers import ignore_ctrl_c, starting_workers

__all__ = ["BatchedSubprocVecEnv", "BatchedVecEnv", "EnvWorkerError", "InProcessFaults", "ReportingSubprocVecEnv"]

# How often a worker that has not answered is checked for being alive, in seconds.
_LIVENESS_S = 1.0
# How long a worker whose pipe closed is given to finish exiting, so that its exit code can be told.
_EXIT_WAIT_S = 5.0


class EnvWorkerError(RuntimeError):
    """An env worker raised or died; the message names the worker and the cause.

    Args:
        message: Which worker and what happened.
        details: The worker's traceback, when it raised.
    """

    def __init__(self, message: str, details: str = "") -> None:
        super().__init__(message)
        self.details = details


@dataclass(frozen=True)
class _Fault:
    """What a worker sends in place of its reply when its env raised."""

    error: str  # "ValueError: message"
    details: str  # the traceback

    @classmethod
    def of(cls, exc: BaseException) -> _Fault:
        return cls(f"{type(exc).__name__}: {exc}", "".join(traceback.format_exception(exc)))


class _Pipe:
    """The parent's end of a worker's pipe: a fault in place of a reply, or a worker gone, is an
    :class:`EnvWorkerError` naming the worker (a bare pipe raises ``EOFError`` or waits forever)."""

    def __init__(self, conn: Connection, process: BaseProcess, name: str) -> None:
        self.conn, self.process, self.name = conn, process, name

    def send(self, message: Any) -> None:
        try:
            self.conn.send(message)
        except OSError:  # BrokenPipeError, ConnectionResetError: the worker is gone
            raise EnvWorkerError(self._died()) from None

    def recv(self) -> Any:
        # A process the env started holds the worker's end of the pipe too, so the end of the pipe
        # may never be seen: the worker's liveness is what tells it is gone.
        while not self.conn.poll(_LIVENESS_S):
            if not self.process.is_alive() and not self.conn.poll():
                raise EnvWorkerError(self._died())
        try:
            reply = self.conn.recv()
        except (EOFError, OSError):
            raise EnvWorkerError(self._died()) from None
        if isinstance(reply, _Fault):
            raise EnvWorkerError(f"{self.name} raised {reply.error}", reply.details)
        return reply

    def close(self) -> None:
        self.conn.close()

    def _died(self) -> str:
        self.process.join(_EXIT_WAIT_S)
        code = self.process.exitcode
        if code is None:
            return f"{self.name} closed its pipe and stopped answering"
        if code < 0:
            return f"{self.name} died from signal {signal.Signals(-code).name}"
        return f"{self.name} died with exit code {code}"


def _envs(lo: int, hi: int) -> str:
    """``"env 3"`` or ``"envs 0-3"``: the envs ``lo`` to ``hi - 1`` of the batch."""
    return f"env {lo}" if hi - lo == 1 else f"envs {lo}-{hi - 1}"


class BatchedVecEnv(VecEnv):
    """``num_envs`` SparusMSIS-v0 envs stepped together in this process.

    Args:
        num_envs: Number of envs.
        max_episode_steps: Episodes are truncated after this many steps.
        render_mode: ``"rgb_array"`` to render env pictures with :meth:`get_images`.
        **env_kwargs: ``gym.make`` keywords (``config``, ``map``, ``obs_mode``, config sections).
    """

    def __init__(
        self,
        num_envs: int,
        max_episode_steps: int | None = MAX_EPISODE_STEPS,
        render_mode: str | None = None,
        **env_kwargs: Any,
    ) -> None:
        self.venv = SparusMSISVectorEnv(num_envs, render_mode=render_mode, max_episode_steps=max_episode_steps,
                                        autoreset_mode=AutoresetMode.DISABLED, **env_kwargs)
        self.sim = self.venv.sim
        self.batch = self.venv.batch
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self.metadata = _metadata()
        self._actions: np.ndarray | None = None

    def reset(self) -> VecEnvObs:
        for i in range(self.num_envs):
            self.batch.reset(i, self._seeds[i], self._options[i])
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = self.batch.info_rows()
        return self.sim.observe()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = check_actions(actions, self.num_envs)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_async() must come before step_wait()")
        # An ended env starts over within the step; its info is its last step's, as in SB3.
        step = self.batch.step(self._actions, restart=self.batch.restart, final_obs=True)
        self._actions = None
        result, infos = step.result, step.info_rows()
        if step.ended.any():
            rows = np.flatnonzero(step.ended).tolist()
            for i, first in zip(rows, self.batch.info_rows(rows=rows), strict=True):
                infos[i]["TimeLimit.truncated"] = bool(result.truncated[i] and not result.terminated[i])
                infos[i]["terminal_observation"] = row_of(step.final_obs, i)
                self.reset_infos[i] = first
        return step.obs, result.reward.astype(np.float32), step.ended, infos

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        if self.venv.render_mode != "rgb_array":
            return [None] * self.num_envs
        from sparus_gym.envs.render import Renderer

        if self.venv.renderer is None:
            self.venv.renderer = Renderer(self.venv.config, human=False, fps=self.venv.metadata["render_fps"])
        return [self.venv.renderer.draw(self.sim.render_state(i)) for i in range(self.num_envs)]

    # The envs of a batch are rows of one core, not objects: attributes and methods are the batch's,
    # the same for every index, except the per-env ones below.
    _PER_ENV: ClassVar[dict[str, Callable[[BatchedVecEnv, int], Any]]] = {
        "map": lambda self, i: self.sim.maps[i],
        "np_random": lambda self, i: self.sim.rngs[i],
    }

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        rows = self._get_indices(indices)
        if attr_name in self._PER_ENV:
            return [self._PER_ENV[attr_name](self, i) for i in rows]
        value = getattr(self.venv, attr_name)
        return [value for _ in rows]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        if len(list(self._get_indices(indices))) != self.num_envs:
            raise ValueError(f"{attr_name}: the envs of a batch share their attributes; set it for all of them")
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
                   ) -> list[Any]:
        method = getattr(self.venv, method_name)
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


def _worker(remote: Any, num_envs: int, kwargs: dict[str, Any]) -> None:
    """Serve one share of the batch: a :class:`BatchedVecEnv` in this process."""
    ignore_ctrl_c()
    try:
        env = BatchedVecEnv(num_envs, **kwargs)
        while True:
            cmd, data = remote.recv()
            if cmd == "step":
                env.step_async(data)
                remote.send(env.step_wait())
            elif cmd == "reset":
                env._seeds, env._options = data
                obs = env.reset()
                remote.send((obs, env.reset_infos))
            elif cmd == "get_attr":
                remote.send(env.get_attr(data))
            elif cmd == "set_attr":
                env.set_attr(*data)
                remote.send(None)
            elif cmd == "env_method":
                name, args, kw = data
                remote.send(env.env_method(name, *args, indices=[0], **kw)[0])
            elif cmd == "get_images":
                remote.send(env.get_images())
            elif cmd == "close":
                env.close()
                remote.send(None)
                return
    except (EOFError, KeyboardInterrupt):
        return
    except Exception as exc:  # whatever the env raised, the parent is told what, then the worker ends
        with suppress(OSError):  # a parent already gone has nobody to tell
            remote.send(_Fault.of(exc))


class BatchedSubprocVecEnv(VecEnv):
    """``num_envs`` SparusMSIS-v0 envs split over ``workers`` processes, each a :class:`BatchedVecEnv`.

    Args:
        num_envs: Number of envs.
        workers: Number of worker processes (one per core is the point).
        start_method: multiprocessing start method (``spawn`` by default: safe with threads).
        **kwargs: As for :class:`BatchedVecEnv`.
    """

    def __init__(self, num_envs: int, workers: int = 2, start_method: str = "spawn", **kwargs: Any) -> None:
        if not 1 <= workers <= num_envs:
            raise ValueError(f"workers must be between 1 and num_envs ({num_envs}), got {workers}")
        warm_up(**{k: v for k, v in kwargs.items() if k not in ("max_episode_steps", "render_mode")})
        sizes = [num_envs // workers + (k < num_envs % workers) for k in range(workers)]
        self.bounds = np.cumsum([0, *sizes])
        ctx = mp.get_context(start_method)
        self.remotes, self.processes = [], []
        try:
            with starting_workers(start_method):
                for k, size in enumerate(sizes):
                    parent, child = ctx.Pipe()
                    process = ctx.Process(target=_worker, args=(child, size, kwargs),  # type: ignore[attr-defined]
                                          daemon=True)
                    process.start()
                    child.close()
                    name = f"env worker {k + 1} of {workers} ({_envs(int(self.bounds[k]), int(self.bounds[k + 1]))})"
                    self.remotes.append(_Pipe(parent, process, name))
                    self.processes.append(process)
            # Every worker answers once here, so that one that cannot start fails now, not mid-rollout.
            for remote in self.remotes:
                remote.send(("get_attr", "single_observation_space"))
            replies = [remote.recv() for remote in self.remotes]
            obs_space = replies[0][0]
            self.remotes[0].send(("get_attr", "single_action_space"))
            act_space = self.remotes[0].recv()[0]
        except BaseException:  # a worker that cannot start, or a Ctrl-C: none is left running
            self.terminate()
            raise
        self.closed = False
        super().__init__(num_envs, obs_space, act_space)
        self.metadata = _metadata()

    def _shares(self) -> list[slice]:
        return [slice(int(a), int(b)) for a, b in zip(self.bounds[:-1], self.bounds[1:], strict=True)]

    def reset(self) -> VecEnvObs:
        for remote, share in zip(self.remotes, self._shares(), strict=True):
            remote.send(("reset", (self._seeds[share], self._options[share])))
        results = [remote.recv() for remote in self.remotes]
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [info for _, infos in results for info in infos]
        return _concat([obs for obs, _ in results])

    def step_async(self, actions: np.ndarray) -> None:
        actions = check_actions(actions, self.num_envs)
        for remote, share in zip(self.remotes, self._shares(), strict=True):
            remote.send(("step", actions[share]))

    def step_wait(self) -> VecEnvStepReturn:
        results = [remote.recv() for remote in self.remotes]
        obs = _concat([r[0] for r in results])
        return (obs, np.concatenate([r[1] for r in results]), np.concatenate([r[2] for r in results]),
                [info for r in results for info in r[3]])

    def close(self) -> None:
        if self.closed:
            return
        for remote in self.remotes:
            remote.send(("close", None))
        for remote in self.remotes:
            remote.recv()
        for process in self.processes:
            process.join()
        self.closed = True

    def terminate(self) -> None:
        """Stop the workers without waiting for them (after an interrupt or a fault a reply may be pending)."""
        for process in self.processes:
            process.terminate()
            process.join()
        self.closed = True

    def _owner(self, i: int) -> int:
        return int(np.searchsorted(self.bounds, i, side="right") - 1)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        rows = list(self._get_indices(indices))
        for remote in self.remotes:
            remote.send(("get_attr", attr_name))
        values = [v for remote in self.remotes for v in remote.recv()]
        return [values[i] for i in rows]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        if len(list(self._get_indices(indices))) != self.num_envs:
            raise ValueError(f"{attr_name}: the envs of a batch share their attributes; set it for all of them")
        for remote in self.remotes:
            remote.send(("set_attr", (attr_name, value)))
        for remote in self.remotes:
            remote.recv()

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
                   ) -> list[Any]:
        out = []
        for i in self._get_indices(indices):
            remote = self.remotes[self._owner(i)]
            remote.send(("env_method", (method_name, method_args, method_kwargs)))
            out.append(remote.recv())
        return out

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        for remote in self.remotes:
            remote.send(("get_images", None))
        return [image for remote in self.remotes for image in remote.recv()]


def _subproc_worker(remote: Connection, parent_remote: Connection, env_fn_wrapper: CloudpickleWrapper) -> None:
    """SB3's worker loop, telling the parent what its env raised before the worker ends of it."""
    from stable_baselines3.common.vec_env.subproc_vec_env import _worker as serve

    ignore_ctrl_c()
    try:
        serve(remote, parent_remote, env_fn_wrapper)
    except Exception as exc:  # whatever the env raised, the parent is told what, then the worker ends
        with suppress(OSError):  # a parent already gone has nobody to tell
            remote.send(_Fault.of(exc))


class ReportingSubprocVecEnv(SubprocVecEnv):
    """SB3's ``SubprocVecEnv`` (one process per env) whose worker that raises or dies is an
    :class:`EnvWorkerError` naming it (SB3's own dies of an env's exception without a word and leaves
    the parent an ``EOFError``).

    Args:
        env_fns: Functions making the envs, one per worker.
        start_method: multiprocessing start method (``spawn`` by default: safe with threads).
    """

    def __init__(self, env_fns: list[Callable[[], gym.Env]], start_method: str = "spawn") -> None:
        # SubprocVecEnv.__init__ would start SB3's worker, which cannot report; the rest is as there.
        ctx = mp.get_context(start_method)
        self.remotes, self.processes = [], []
        self.waiting = False
        self.closed = False
        try:
            with starting_workers(start_method):
                for k, env_fn in enumerate(env_fns):
                    parent, child = ctx.Pipe()
                    args = (child, parent, CloudpickleWrapper(env_fn))
                    process = ctx.Process(target=_subproc_worker, args=args, daemon=True)  # type: ignore[attr-defined]
                    process.start()
                    child.close()
                    self.remotes.append(_Pipe(parent, process, f"env worker {k + 1} of {len(env_fns)} (env {k})"))
                    self.processes.append(process)
            # Every worker answers once here, so that one that cannot start fails now, not mid-rollout.
            for remote in self.remotes:
                remote.send(("get_spaces", None))
            replies = [remote.recv() for remote in self.remotes]
            observation_space, action_space = replies[0]
        except BaseException:  # a worker that cannot start, or a Ctrl-C: none is left running
            self.terminate()
            raise
        VecEnv.__init__(self, len(env_fns), observation_space, action_space)

    def terminate(self) -> None:
        """Stop the workers without waiting for them (after an interrupt or a fault a reply may be pending)."""
        for process in self.processes:
            process.terminate()
            process.join()
        self.closed = True


class InProcessFaults(VecEnvWrapper):
    """Envs stepped in this process, an exception of theirs raised as :class:`EnvWorkerError`: a trainer
    then stops on it as on a worker's (saving a checkpoint), while its own errors stay what they are."""

    def reset(self) -> VecEnvObs:
        try:
            return self.venv.reset()
        except Exception as exc:
            raise self._fault(exc) from exc

    def step_wait(self) -> VecEnvStepReturn:
        try:
            return self.venv.step_wait()
        except Exception as exc:
            raise self._fault(exc) from exc

    def _fault(self, exc: Exception) -> EnvWorkerError:
        fault = _Fault.of(exc)
        return EnvWorkerError(f"the envs in the training process raised {fault.error}", fault.details)


def _metadata() -> dict[str, Any]:
    """The single env's metadata, as DummyVecEnv passes it on: ``VecEnv.__init__`` keeps only
    ``render_modes``, and video recorders without ``render_fps`` write 30 fps."""
    metadata = SparusMSISEnv.metadata
    return {**metadata, "render_modes": list(metadata["render_modes"])}


def _concat(parts: list[Any]) -> Any:
    if isinstance(parts[0], dict):
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return np.concatenate(parts)
