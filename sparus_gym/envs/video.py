"""Animated GIFs of episodes from ``render_mode="rgb_array"`` frames."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["Recorder", "side_by_side"]


class Recorder:
    """Collects every ``every``-th frame of an episode, halved in size, and writes them as a GIF.

    Frames are shrunk as they arrive: a 20-minute episode at full size would hold gigabytes.
    """

    def __init__(self, every: int = 8, frame_ms: int = 100) -> None:
        if every < 1:
            raise ValueError(f"record every N-th step needs N >= 1, got {every}")
        try:
            from PIL import Image
        except ImportError as exc:  # pillow comes with the render extra
            raise ImportError('recording needs pillow: pip install "sparus-gym[render]"') from exc
        self._image = Image
        self.every, self.frame_ms = every, frame_ms
        self.frames: list[Any] = []
        self._steps = 0

    def step(self, env: gym.Env, final: bool = False) -> None:
        """Record ``env``'s frame after a reset or step if it is an ``every``-th one, the first or the last.

        Only the kept frames are rendered: drawing one costs more than stepping the env.
        """
        if self._steps % self.every == 0 or final:
            frame: np.ndarray = env.render()  # type: ignore[assignment]
            self._keep(frame)
        self._steps += 1

    def add(self, frame: np.ndarray, final: bool = False) -> None:
        """Record a picture drawn elsewhere (a window's) if it is an ``every``-th one, the first or the last."""
        if self._steps % self.every == 0 or final:
            self._keep(frame)
        self._steps += 1

    def _keep(self, frame: np.ndarray) -> None:
        image = self._image.fromarray(frame)
        self.frames.append(image.resize((frame.shape[1] // 2, frame.shape[0] // 2)))

    def save(self, path: Path) -> str:
        """Write the animation to ``path`` (a GIF)."""
        if not self.frames:
            raise RuntimeError("no frames recorded")
        self.frames[0].save(path, save_all=True, append_images=self.frames[1:], duration=self.frame_ms, loop=0,
                            optimize=True)
        return str(path)


def side_by_side(gifs: list[Path], path: Path, frame_ms: int = 100) -> str:
    """One GIF of ``gifs`` playing side by side, frame for frame; a shorter one holds its last frame."""
    from PIL import Image, ImageSequence

    movies = []
    for gif in gifs:
        with Image.open(gif) as im:
            movies.append([frame.convert("RGB") for frame in ImageSequence.Iterator(im)])
    width, height = sum(m[0].width for m in movies), max(m[0].height for m in movies)
    out = []
    for k in range(max(len(m) for m in movies)):
        canvas = Image.new("RGB", (width, height))
        left = 0
        for movie in movies:
            frame = movie[min(k, len(movie) - 1)]
            canvas.paste(frame, (left, 0))
            left += frame.width
        out.append(canvas)
    out[0].save(path, save_all=True, append_images=out[1:], duration=frame_ms, loop=0, optimize=True)
    return str(path)
