"""Drive the Sparus II yourself with the keyboard: ``sparus-gym play`` (needs ``pip install ".[render]"``).

The window is the env's own ``render_mode="human"`` picture (sonar fan, detections, panel), with the
keys at the foot of the panel. Up and down step the surge set-point; left and right, while held,
ask for the full yaw rate to port or starboard; space pauses; R starts a new episode; Q or Escape quits.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["KEYS", "SURGE_STEP", "play"]

#: The keys, as the window lists them.
KEYS = (
    ("up / down", "surge set-point +/- 0.25"),
    ("left / right", "turn to port / starboard (held)"),
    ("space", "pause"),
    ("r", "new episode"),
    ("q / esc", "quit"),
)
#: How much one press of up or down changes the surge set-point (of the action's [-1, 1]).
SURGE_STEP = 0.25


def play(env_kwargs: dict[str, Any], seed: int | None = None, record: Path | None = None,
         before_frame: Callable[[int, Any], None] | None = None) -> list[dict[str, Any]]:
    """Run the keyboard loop until the window is closed or Q is pressed; the ended episodes' outcomes.

    ``record`` writes every 4th frame to a GIF. ``before_frame(k, env)`` runs before the events of
    frame ``k`` are read (scripted key events in tests post them there).
    """
    import gymnasium as gym

    recorder = None
    if record is not None:
        from sparus_gym.envs.video import Recorder

        recorder = Recorder(every=4)
    env = gym.make("SparusMSIS-v0", render_mode="human", **env_kwargs)
    env.reset(seed=seed)
    renderer = env.unwrapped.renderer  # type: ignore[attr-defined]
    pygame = renderer.pygame
    renderer.notes = [f"{key}: {what}" for key, what in KEYS]
    turn_keys = {pygame.K_LEFT: 1.0, pygame.K_RIGHT: -1.0}  # positive yaw rate turns counter-clockwise
    held: set[int] = set()
    surge, paused, frame = 0.0, False, 0
    outcomes: list[dict[str, Any]] = []
    try:
        while True:
            if before_frame is not None:
                before_frame(frame, env)
            frame += 1
            quit_now, new_episode = False, False
            for event in pygame.event.get():
                if event.type == pygame.QUIT or (event.type == pygame.KEYDOWN and event.key in (pygame.K_q,
                                                                                                  pygame.K_ESCAPE)):
                    quit_now = True
                elif event.type == pygame.KEYDOWN:
                    held.add(event.key)
                    if event.key in (pygame.K_UP, pygame.K_DOWN):
                        step = SURGE_STEP if event.key == pygame.K_UP else -SURGE_STEP
                        surge = float(np.clip(surge + step, -1.0, 1.0))
                    paused ^= event.key == pygame.K_SPACE
                    new_episode |= event.key == pygame.K_r
                elif event.type == pygame.KEYUP:
                    held.discard(event.key)
            if quit_now:
                return outcomes
            if new_episode:
                env.reset()
                surge, paused = 0.0, False
                continue
            if paused:
                env.render()  # keeps the window responsive
                continue
            yaw = sum(rate for key, rate in turn_keys.items() if key in held)
            _, _, terminated, truncated, info = env.step(np.array([surge, yaw], dtype=np.float32))
            if recorder is not None:
                recorder.add(_frame(pygame, renderer), final=terminated or truncated)
            if terminated or truncated:
                outcomes.append({k: info[k] for k in ("is_success", "collision", "out_of_bounds", "time")})
                env.reset()
                surge = 0.0
    finally:
        env.close()
        if recorder is not None and recorder.frames and record is not None:
            recorder.save(record)


def _frame(pygame: Any, renderer: Any) -> np.ndarray:
    """The picture now in the window, as an (H, W, 3) array."""
    return np.transpose(pygame.surfarray.array3d(renderer.canvas), (1, 0, 2))
