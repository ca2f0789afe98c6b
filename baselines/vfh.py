"""VFH+ (Ulrich & Borenstein 1998), after the Player/Orca implementation, on the sonar detections.

The remembered detections form a certainty grid around the vehicle (count per cell, capped); each
cell of the active window adds ``c² (a - b d²)`` to the polar-histogram sectors its enlarged
silhouette covers (arcsin((r_robot + d_safe) / d)); a two-threshold hysteresis gives the binary
histogram; the turning circles of the current speed mask what the vehicle cannot reach; free valleys
give candidate directions (the centre of a narrow one, the borders and the goal direction in a wide
one) and the cheapest by ``μ1 Δ(goal) + μ2 Δ(heading) + μ3 Δ(previous)`` is steered. Purely local, it
keeps VFH's known failure modes: traps in U-shapes and dead ends, gaps closed by the enlargement,
hesitation between similar valleys.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from sparus_gym.baselines.base import ScriptedPolicy
from sparus_gym.baselines.simple import goal_bearing

from sparus_gym.checks import check_parameters
from sparus_gym.config import EnvConfig
from sparus_gym.envs.observation import NAV_FIELDS

__all__ = ["VFHParams", "VFHPolicy"]

_SURGE, _YAW_RATE = NAV_FIELDS.index("surge"), NAV_FIELDS.index("yaw_rate")


@dataclass(frozen=True)
class VFHParams:
    """VFH+ parameters; values in ``configs/baselines/vfh.yaml``."""

    #: Sane ranges: zeros that divide, and values that would size a grid beyond memory, are refused.
    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "sectors": (8, 720),
        "cell": (0.05, 10.0),
        "certainty_max": (1.0, 1000.0),
        "window": (1.0, 100.0),
        "safety_distance": (0.0, 10.0),
        "threshold_low": (0.0, 1000000.0),
        "threshold_high": (0.0, 1000000.0),
        "wide_valley": (1, 720),
        "mu_goal": (0.0, 1000.0),
        "mu_heading": (0.0, 1000.0),
        "mu_previous": (0.0, 1000.0),
        "max_surge": (0.0, 1.0),
        "narrow_surge": (0.0, 1.0),
        "heading_gain": (0.0, 100.0),
        "damping": (0.0, 10.0),
    }

    sectors: int  # polar histogram sectors (alpha = 360° / sectors)
    cell: float  # certainty-grid cell [m]
    certainty_max: float  # a cell's certainty is its detection count, capped here
    window: float  # active window radius [m]
    safety_distance: float  # [m]
    threshold_low: float  # hysteresis: below this a sector is free
    threshold_high: float  # above this a sector is blocked
    wide_valley: int  # s_max: valleys wider than this many sectors are "wide"
    mu_goal: float
    mu_heading: float
    mu_previous: float
    max_surge: float  # surge command through a wide valley (fraction of full)
    narrow_surge: float  # surge command through a narrow valley
    heading_gain: float  # yaw-rate command per radian of heading error
    damping: float  # yaw-rate command removed per unit of normalised measured yaw rate

    def __post_init__(self) -> None:
        if self.threshold_low > self.threshold_high:
            raise ValueError("vfh.threshold_low must not exceed vfh.threshold_high")


class VFHPolicy(ScriptedPolicy):
    """VFH+ steering on the remembered detections (``dict`` observations)."""

    obs_mode = "dict"

    def __init__(self, env_config: EnvConfig | dict[str, Any] | None = None, **params: Any) -> None:
        super().__init__(env_config)
        self.params = check_parameters(VFHParams, "vfh", params)
        p = self.params
        #: The hull may point anywhere: its enlarged cells use the farthest point of the hull from its centre.
        self.robot_radius = self.platform.hull_half_length + self.platform.hull_radius
        self.alpha = 2 * math.pi / p.sectors
        self.centres = np.arange(p.sectors) * self.alpha  # CCW from dead ahead
        # a - b d² = 1 at the window's edge and (c_max² (a - b d²)) weighs cells; take a = 1 + b w².
        self.b = 1.0 / p.window**2
        self.reset()

    def reset(self, index: int = 0) -> None:
        self.binary = np.zeros(self.params.sectors, dtype=bool)
        self.previous = 0.0

    def histogram(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Primary polar histogram H_k."""
        p = self.params
        h = np.zeros(p.sectors)
        n = int(obs["detections_count"][0])
        if n == 0:
            return h
        cells, counts = np.unique(np.floor(obs["detections"][:n, :2] / p.cell).astype(np.int64), axis=0,
                                  return_counts=True)
        xy = (cells + 0.5) * p.cell
        d = np.hypot(xy[:, 0], xy[:, 1])
        keep = (d < p.window) & (d > 1e-6)
        if not keep.any():
            return h
        xy, d, c = xy[keep], d[keep], np.minimum(counts[keep], p.certainty_max)
        magnitude = c**2 * (1.0 + self.b * p.window**2 - self.b * d**2)
        beta = np.arctan2(xy[:, 1], xy[:, 0])
        gamma = np.arcsin(np.minimum((self.robot_radius + p.safety_distance) / d, 1.0))
        # Each cell covers the sectors whose centre lies within ±gamma of its direction.
        off = np.abs(np.remainder(self.centres[None, :] - beta[:, None] + math.pi, 2 * math.pi) - math.pi)
        return ((off <= gamma[:, None] + 0.5 * self.alpha) * magnitude[:, None]).sum(axis=0)

    def act(self, obs: dict[str, np.ndarray], index: int) -> np.ndarray:
        p = self.params
        h = self.histogram(obs)
        self.binary = np.where(h > p.threshold_high, True, np.where(h < p.threshold_low, False, self.binary))
        blocked = self.binary | self._masked(obs)
        target = goal_bearing(obs["nav"])
        yaw_rate = float(obs["nav"][_YAW_RATE])
        if blocked.all():  # boxed in: stop and turn towards the goal side
            return np.array([0.0, math.copysign(1.0, target)])
        candidates, narrow = self._candidates(blocked, target)
        cost = (p.mu_goal * _delta(candidates, target) + p.mu_heading * _delta(candidates, 0.0)
                + p.mu_previous * _delta(candidates, self.previous))
        k = int(np.argmin(cost))
        direction = float(math.remainder(candidates[k], 2 * math.pi))
        self.previous = direction
        surge = (p.narrow_surge if narrow[k] else p.max_surge) * max(0.2, math.cos(direction))
        yaw = p.heading_gain * direction - p.damping * yaw_rate
        return np.clip(np.array([surge, yaw]), -1.0, 1.0)

    def _masked(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Sectors the vehicle cannot reach past its turning circles (VFH+ step 4)."""
        p = self.params
        mask = np.zeros(p.sectors, dtype=bool)
        n = int(obs["detections_count"][0])
        speed = max(float(obs["nav"][_SURGE]) * self.platform.max_surge, 0.0)
        if n == 0 or speed <= 0:
            return mask
        radius = speed / max(self.platform.max_yaw_rate, 1e-6)
        xy = obs["detections"][:n, :2].astype(float)
        xy = xy[np.hypot(xy[:, 0], xy[:, 1]) < p.window]
        reach = radius + self.robot_radius + p.safety_distance
        bearing = np.remainder(np.arctan2(xy[:, 1], xy[:, 0]), 2 * math.pi)  # [0, 2π), CCW from ahead
        left = np.hypot(xy[:, 0], xy[:, 1] - radius) < reach  # circle centred to port
        right = np.hypot(xy[:, 0], xy[:, 1] + radius) < reach
        phi_l = bearing[left].min() if left.any() else math.pi
        phi_r = bearing[right].max() if right.any() else math.pi
        angle = self.centres
        mask |= (angle >= phi_l) & (angle <= math.pi)  # beyond the innermost blocked port direction
        mask |= (angle <= phi_r) & (angle >= math.pi)
        return mask

    def _candidates(self, blocked: np.ndarray, target: float) -> tuple[np.ndarray, np.ndarray]:
        """Candidate directions of the free valleys, and whether each comes from a narrow valley."""
        p = self.params
        if not blocked.any():  # one valley all around: the goal direction is a candidate
            return np.array([target]), np.array([False])
        free = ~blocked
        start = int(np.flatnonzero(blocked)[0])  # rotate so that index 0 is blocked: valleys do not wrap
        order = np.roll(np.arange(p.sectors), -start)
        f = free[order]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], f.astype(int), [0]])))
        out, narrow = [], []
        for a, b in zip(edges[::2], edges[1::2] - 1, strict=True):
            width = b - a + 1
            lo = self.centres[order[a]]  # the valley's right (clockwise-most) sector
            if width > p.wide_valley:
                out += [lo + 0.5 * p.wide_valley * self.alpha, lo + (width - 1 - 0.5 * p.wide_valley) * self.alpha]
                narrow += [False, False]
                rel = math.remainder(target - lo, 2 * math.pi) % (2 * math.pi)
                if rel <= (width - 1) * self.alpha:
                    out.append(target)
                    narrow.append(False)
            else:
                out.append(lo + 0.5 * (width - 1) * self.alpha)
                narrow.append(True)
        return np.array(out), np.array(narrow)


def _delta(a: np.ndarray, b: float) -> np.ndarray:
    """Absolute angular difference [rad]."""
    return np.abs(np.remainder(a - b + math.pi, 2 * math.pi) - math.pi)
