"""``sparus-gym play``, driven by scripted key events in pygame's headless video driver."""

from __future__ import annotations

import math
import os

import pytest

pygame = pytest.importorskip("pygame", reason='play needs pygame: pip install ".[render]"')
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # no display needed

from sparus_gym.envs.play import play  # noqa: E402


def _key(kind: int, key: int) -> None:
    pygame.event.post(pygame.event.Event(kind, key=key, mod=0, unicode="", scancode=0))


def test_the_keys_drive_the_vehicle_and_reset_and_quit(tmp_path):
    poses: dict[int, tuple[float, float, float, float]] = {}
    script = {0: [(pygame.KEYDOWN, pygame.K_UP)] * 4,  # full surge
              25: [(pygame.KEYDOWN, pygame.K_LEFT)], 45: [(pygame.KEYUP, pygame.K_LEFT)],
              46: [(pygame.KEYDOWN, pygame.K_SPACE)], 50: [(pygame.KEYDOWN, pygame.K_SPACE)],
              51: [(pygame.KEYDOWN, pygame.K_r)], 53: [(pygame.KEYDOWN, pygame.K_q)]}

    def before_frame(k, env):
        sim = env.unwrapped.sim
        poses[k] = (float(sim.world.x[0]), float(sim.world.y[0]), float(sim.world.yaw[0]), float(sim.time[0]))
        for kind, key in script.get(k, []):
            _key(kind, key)

    gif = tmp_path / "drive.gif"
    play({"map": "stone-field", "current": {"speed": 0.0}}, seed=0, record=gif, before_frame=before_frame)
    x0, y0, yaw0, _ = poses[0]
    x, y, yaw, t = poses[25]
    assert t == pytest.approx(12.5)  # frames 0-24 stepped once each, 0.5 s a step
    assert math.hypot(x - x0, y - y0) > 6.0 and abs(yaw - yaw0) < 0.05  # ahead, straight
    assert poses[45][2] - poses[25][2] > 0.5  # held left: a counter-clockwise turn
    assert poses[50][3] == poses[47][3]  # paused: time stands still
    assert poses[53][3] <= 0.5 and math.hypot(poses[53][0] - x0, poses[53][1] - y0) < 0.2  # a new episode
    assert gif.stat().st_size > 10_000


def test_the_window_shows_the_rgb_array_frame_of_the_same_state():
    import gymnasium as gym
    import numpy as np

    human = gym.make("SparusMSIS-v0", render_mode="human", map="breakwater")
    offscreen = gym.make("SparusMSIS-v0", render_mode="rgb_array", map="breakwater")
    for env in (human, offscreen):
        env.reset(seed=3)
        for _ in range(12):
            env.step(np.array([0.8, 0.3], dtype=np.float32))
    # The human env drew its last step into the window (headless driver: the same surface, no screen).
    window = np.transpose(pygame.surfarray.array3d(pygame.display.get_surface()), (1, 0, 2))
    np.testing.assert_array_equal(window, offscreen.render())
    human.close()
    offscreen.close()


def test_a_real_x_window_shows_the_rgb_array_frame(tmp_path):
    """The human window on an X server (Xvfb), read back from the screen by a separate process."""
    import select
    import shutil
    import subprocess
    import sys

    import numpy as np

    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (.ci/run installs it where it can): the headless-driver test stands in")
    # -displayfd: the server picks a free display and writes its number once it accepts clients.
    server = subprocess.Popen(["Xvfb", "-displayfd", "1", "-screen", "0", "1280x720x24"], stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL, text=True)
    try:
        assert server.stdout is not None
        ready, _, _ = select.select([server.stdout], [], [], 60.0)
        assert ready, "Xvfb did not report a display within 60 s"
        display = f":{server.stdout.readline().strip()}"
        script = (
            "import gymnasium as gym, numpy as np, pygame, sparus_gym\n"
            "env = gym.make('SparusMSIS-v0', render_mode='human', map='breakwater')\n"
            "env.reset(seed=3)\n"
            "for _ in range(12): env.step(np.array([0.8, 0.3], dtype=np.float32))\n"
            f"pygame.image.save(pygame.display.get_surface(), {str(tmp_path / 'screen.png')!r})\n"
        )
        env = {**os.environ, "DISPLAY": display, "SDL_VIDEODRIVER": "x11"}
        subprocess.run([sys.executable, "-c", script], env=env, check=True, timeout=120)
    finally:
        server.terminate()
    import gymnasium as gym

    offscreen = gym.make("SparusMSIS-v0", render_mode="rgb_array", map="breakwater")
    offscreen.reset(seed=3)
    for _ in range(12):
        offscreen.step(np.array([0.8, 0.3], dtype=np.float32))
    screen = np.transpose(pygame.surfarray.array3d(pygame.image.load(str(tmp_path / "screen.png"))), (1, 0, 2))
    np.testing.assert_array_equal(screen, offscreen.render())
