"""Bug2 (Lumelsky & Stepanov 1987) on the remembered detections.

Follow the M-line from the start to the goal; on meeting an obstacle at the hit point H, follow its
boundary keeping it to starboard until the M-line is met again closer to the goal than H with the
way to the goal clear (leave and go on), or H is reached again (the goal is unreachable: give up).
Its known failure modes stay: a row of columns closer than twice the stand-off is followed as one
boundary, out to the edge of the map, which Bug2 does not know; sonar walls are fragmented, so a gap
between detections can read as a way through or end the wall too early; low rocks the sonar sees
are followed like walls; cluttered fields make long detours and false "unreachable" verdicts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from sparus_gym.baselines.base import ScriptedPolicy

from sparus_gym.checks import check_parameters
from sparus_gym.config import EnvConfig
from sparus_gym.envs.observation import NAV_FIELDS

__all__ = ["Bug2Params", "Bug2Policy"]

_YAW_RATE = NAV_FIELDS.index("yaw_rate")


@dataclass(frozen=True)
class Bug2Params:
    """Bug2 parameters; values in ``configs/baselines/bug2.yaml``."""

    #: Sane ranges: zeros that divide, and values that would size a grid beyond memory, are refused.
    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "hit_distance": (0.001, 50.0),
        "hit_cone": (0.001, 180.0),
        "wall_distance": (0.001, 50.0),
        "front_distance": (0.001, 50.0),
        "wall_gain": (0.0, 100.0),
        "mline_tolerance": (0.001, 50.0),
        "leave_margin": (0.0, 50.0),
        "clear_distance": (0.001, 100.0),
        "loop_radius": (0.001, 50.0),
        "follow_surge": (0.0, 1.0),
        "go_surge": (0.0, 1.0),
        "heading_gain": (0.0, 100.0),
        "damping": (0.0, 10.0),
    }

    hit_distance: float  # an obstacle this close ahead ends motion along the M-line [m]
    hit_cone: float  # half-angle of "ahead" [deg]
    wall_distance: float  # stand-off kept while following the boundary [m]
    front_distance: float  # while following, an obstacle this close ahead turns the vehicle to port [m]
    wall_gain: float  # heading correction per metre of stand-off error [rad/m]
    mline_tolerance: float  # on the M-line when this close to it [m]
    leave_margin: float  # leave only if this much closer to the goal than at the hit point [m]
    clear_distance: float  # the way to the goal must be free this far to leave [m]
    loop_radius: float  # back within this of the hit point after going away: unreachable [m]
    follow_surge: float  # surge command while following (fraction of full)
    go_surge: float  # surge command on the M-line
    heading_gain: float  # yaw-rate command per radian of heading error
    damping: float  # yaw-rate command removed per unit of normalised measured yaw rate


class Bug2Policy(ScriptedPolicy):
    """Bug2 with a starboard-hand boundary following (``dict`` observations)."""

    obs_mode = "dict"

    def __init__(self, env_config: EnvConfig | dict[str, Any] | None = None, **params: Any) -> None:
        super().__init__(env_config)
        self.params = check_parameters(Bug2Params, "bug2", params)
        self.reset()

    def reset(self, index: int = 0) -> None:
        self.start: np.ndarray | None = None
        self.hit: np.ndarray | None = None
        self.left_hit = False
        self.gave_up = False

    def act(self, obs: dict[str, np.ndarray], index: int) -> np.ndarray:
        p = self.params
        x, y, yaw = (float(v) for v in obs["pose"])
        here, goal = np.array([x, y]), obs["goal"][:2].astype(float)
        if self.start is None:
            self.start = here
        n = int(obs["detections_count"][0])
        rel = obs["detections"][:n, :2].astype(float)  # body frame
        dist = np.hypot(rel[:, 0], rel[:, 1])
        bearing = np.arctan2(rel[:, 1], rel[:, 0])
        goal_dir = math.remainder(math.atan2(goal[1] - y, goal[0] - x) - yaw, math.tau)
        if self.hit is None:
            ahead = (np.abs(bearing) < math.radians(p.hit_cone)) & (dist < p.hit_distance)
            if not ahead.any():
                return self._steer(goal_dir, p.go_surge, obs)
            self.hit, self.left_hit = here, False
        assert self.hit is not None
        to_goal = float(np.hypot(*(goal - here)))
        from_hit = float(np.hypot(*(here - self.hit)))
        if from_hit > 2 * p.loop_radius:
            self.left_hit = True
        elif self.left_hit and from_hit < p.loop_radius:
            self.gave_up = True  # back at H: Bug2 declares the goal unreachable
            return np.zeros(2)
        if self._on_mline(here, goal) and to_goal < float(np.hypot(*(goal - self.hit))) - p.leave_margin:
            toward = np.abs(np.remainder(bearing - goal_dir + math.pi, math.tau) - math.pi) < math.radians(p.hit_cone)
            if not (toward & (dist < p.clear_distance)).any():
                self.hit = None
                return self._steer(goal_dir, p.go_surge, obs)
        if n == 0:  # the wall vanished from memory: turn to starboard to find it again
            return self._steer(-0.5, p.follow_surge, obs)
        # Something ahead inside the stand-off closes the way along the wall (an inner corner, or
        # the next obstacle of a field): turn to port, away from the followed side, before anything else.
        front = (np.abs(bearing) < math.radians(p.hit_cone)) & (dist < p.front_distance)
        if front.any():
            return self._steer(math.pi / 2, p.follow_surge, obs)
        # Keep the nearest detection to starboard: head along its tangent, turning towards it when
        # farther than the stand-off and away when nearer (at most 60°).
        k = int(np.argmin(dist))
        tangent = bearing[k] + math.pi / 2
        heading = tangent - float(np.clip(p.wall_gain * (dist[k] - p.wall_distance), -math.pi / 3, math.pi / 3))
        return self._steer(math.remainder(heading, math.tau), p.follow_surge, obs)

    def _on_mline(self, here: np.ndarray, goal: np.ndarray) -> bool:
        assert self.start is not None
        return _line_distance(here, self.start, goal) < self.params.mline_tolerance

    def _steer(self, heading: float, surge: float, obs: dict[str, np.ndarray]) -> np.ndarray:
        p = self.params
        yaw = p.heading_gain * heading - p.damping * float(obs["nav"][_YAW_RATE])
        return np.clip(np.array([surge * max(0.2, math.cos(heading)), yaw]), -1.0, 1.0)


def _line_distance(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from ``point`` to the infinite line through ``a`` and ``b``."""
    d = b - a
    norm = float(np.hypot(*d))
    if norm < 1e-9:
        return float(np.hypot(*(point - a)))
    return abs(float(d[0] * (point[1] - a[1]) - d[1] * (point[0] - a[0]))) / norm
