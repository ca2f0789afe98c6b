"""sparus-gym: a Gymnasium benchmark for MSIS-sonar obstacle avoidance by a Sparus II AUV.

Importing the package registers ``SparusMSIS-v0``; ``gym.make("sparus_gym:SparusMSIS-v0")`` imports
it on demand (what subprocess vector envs and RLlib workers need, since Gymnasium 1.x loads no
entry-point plugins).
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from .jit import drop_stale_kernels

__version__ = "0.12.0"
__all__ = ["MAX_EPISODE_STEPS", "__version__"]

#: Time limit of ``SparusMSIS-v0``: 1200 steps of 0.5 s = 10 minutes.
MAX_EPISODE_STEPS = 1200


def _register() -> None:
    # Idempotent: re-importing (e.g. in forkserver workers) must not warn about overriding.
    if "SparusMSIS-v0" not in registry:
        register(
            id="SparusMSIS-v0",
            entry_point="sparus_gym.envs.sparus_msis:SparusMSISEnv",
            vector_entry_point="sparus_gym.envs.vector:SparusMSISVectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )


drop_stale_kernels()
_register()
