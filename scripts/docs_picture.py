"""Render the README picture: the reactive demo policy mid-way through the thesis's stone field.

    python scripts/docs_picture.py docs/sparus-msis.png
"""

from __future__ import annotations

import sys

import gymnasium as gym
import numpy as np
from PIL import Image
from sparus_gym.baselines import make_baseline

import sparus_gym  # noqa: F401 (registers the env)


def main(path: str, steps: int = 150) -> None:
    env = gym.make("SparusMSIS-v0", map="stone-field", render_mode="rgb_array")
    policy = make_baseline("reactive")
    obs, _ = env.reset(seed=0)
    for _ in range(steps):
        obs, *_ = env.step(policy.predict(obs)[0])
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    Image.fromarray(frame).save(path)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/sparus-msis.png")
