"""sparus-gym: a Gymnasium benchmark for MSIS-sonar obstacle avoidance by a Sparus II AUV.

Importing the package registers ``SparusMSIS-v0``; ``gym.make("sparus_gym:SparusMSIS-v0")`` imports
it on demand (what subprocess vector envs and RLlib workers need, since Gymnasium 1.x loads no
entry-point plugins). The registration waits for gymnasium to be imported, and the check of numba's
kernel cache (:func:`sparus_gym.jit.drop_stale_kernels`) for numba: importing the package itself
costs neither (``sparus-gym --help`` answers at once).
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence
    from importlib.machinery import ModuleSpec
    from types import ModuleType

__version__ = "0.13.0.dev0"
__all__ = ["MAX_EPISODE_STEPS", "__version__"]

#: Time limit of ``SparusMSIS-v0``: 1200 steps of 0.5 s = 10 minutes.
MAX_EPISODE_STEPS = 1200


def _register() -> None:
    from gymnasium.envs.registration import register, registry

    # Idempotent: re-importing (e.g. in forkserver workers) must not warn about overriding.
    if "SparusMSIS-v0" not in registry:
        register(
            id="SparusMSIS-v0",
            entry_point="sparus_gym.envs.sparus_msis:SparusMSISEnv",
            vector_entry_point="sparus_gym.envs.vector:SparusMSISVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )


def _drop_stale_kernels() -> None:
    from sparus_gym.jit import drop_stale_kernels

    drop_stale_kernels()  # before any kernel is loaded: they are loaded when first called, after numba's import


class _AfterImport:
    """A finder on ``sys.meta_path`` that runs ``hooks[name]()`` right after module ``name`` is first
    imported (and executed whole)."""

    def __init__(self, hooks: dict[str, Callable[[], None]]) -> None:
        self.hooks = hooks

    def find_spec(self, name: str, path: Sequence[str] | None, target: ModuleType | None = None
                  ) -> ModuleSpec | None:
        if name not in self.hooks:
            return None
        hook = self.hooks.pop(name)
        for finder in sys.meta_path:  # the finder that would have found it without this one
            find = getattr(finder, "find_spec", None)
            if finder is self or find is None:
                continue
            spec = find(name, path, target)
            if spec is not None:
                break
        else:
            return None
        loader = spec.loader
        exec_module = getattr(loader, "exec_module", None)
        if exec_module is None:  # not a module that executes (a namespace package): nothing to follow
            return spec

        def exec_then_hook(module: ModuleType) -> None:
            exec_module(module)
            hook()

        setattr(loader, "exec_module", exec_then_hook)  # noqa: B010 (a loader is made per module found)
        return spec


def _after_import(hooks: dict[str, Callable[[], None]]) -> None:
    waiting = {}
    for name, hook in hooks.items():
        if name in sys.modules:
            hook()
        else:
            waiting[name] = hook
    if waiting:
        sys.meta_path.insert(0, _AfterImport(waiting))


_after_import({"numba": _drop_stale_kernels, "gymnasium": _register})


def _old_names() -> None:
    from sparus_gym._moved import install

    install()


_old_names()
