"""Observation types, selected by ``obs_mode``; each has ``space()`` and ``observe(state)``.

Everything here comes from what the vehicle itself knows: the navigation estimate, the sonar and
the detector. Nothing reads the true map, so a scripted baseline that uses an observation sees
exactly what a learned policy may see.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from gymnasium import spaces

from .config import EnvConfig
from .sonar import Pings

__all__ = [
    "NAV_FIELDS",
    "DictObservation",
    "ImageObservation",
    "Observation",
    "SectorsObservation",
    "Snapshot",
    "make_observation",
]

#: Fields of the navigation vector shared by every mode, all scaled to [-1, 1].
NAV_FIELDS = (
    "goal_distance",  # estimated distance to the goal / goal_scale, clipped to 1
    "goal_sin",  # sine of the goal bearing relative to the estimated heading
    "goal_cos",
    "surge",  # DVL surge speed / max_surge
    "sway",  # DVL sway speed / max_surge
    "yaw_rate",  # gyro yaw rate / max_yaw_rate
    "head_sin",  # sonar head angle relative to the bow
    "head_cos",
    "prev_surge",  # previous action
    "prev_yaw",
)

#: Columns of the ``beams`` array of the ``dict`` mode (one row per ping of the last step).
BEAM_FIELDS = ("x", "y", "bearing", "free_range", "valid")
#: Columns of the ``detections`` array of the ``dict`` mode.
DETECTION_FIELDS = ("x", "y", "age", "intensity")


@dataclass(slots=True)
class Snapshot:
    """What the vehicle knows after a step, in its navigation frame."""

    pose_est: tuple[float, float, float]  # x, y [m], yaw [rad]
    velocity_est: tuple[float, float, float]  # DVL u, v [m/s], gyro r [rad/s]
    goal: tuple[float, float, float]  # goal x, y, radius [m] (known mission target)
    head_angle: float  # sonar head angle relative to the bow [rad]
    prev_action: np.ndarray  # (2,) last clipped action
    time: float  # [s]
    image: np.ndarray  # (head positions, bins) uint8, latest beam at each head position
    detections: tuple[np.ndarray, np.ndarray, np.ndarray]  # remembered xy (n, 2), ping time, intensity
    pings: Pings | None  # the pings of the last step and their detections


class Observation(Protocol):
    """An observation type."""

    def space(self) -> spaces.Space:
        """The observation space."""
        ...

    def observe(self, snap: Snapshot) -> Any:
        """The observation of ``snap``."""
        ...


class _Nav:
    def __init__(self, config: EnvConfig) -> None:
        self.goal_scale = config.observation.goal_scale
        self.max_surge = config.vehicle.max_surge
        self.max_yaw_rate = config.vehicle.max_yaw_rate

    def space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, (len(NAV_FIELDS),), np.float32)

    def observe(self, snap: Snapshot) -> np.ndarray:
        x, y, yaw = snap.pose_est
        gx, gy, _ = snap.goal
        dx, dy = gx - x, gy - y
        bearing = math.atan2(dy, dx) - yaw
        u, v, r = snap.velocity_est
        out = np.array(
            [
                math.hypot(dx, dy) / self.goal_scale,
                math.sin(bearing),
                math.cos(bearing),
                u / self.max_surge,
                v / self.max_surge,
                r / self.max_yaw_rate,
                math.sin(snap.head_angle),
                math.cos(snap.head_angle),
                snap.prev_action[0],
                snap.prev_action[1],
            ],
            dtype=np.float32,
        )
        return np.clip(out, -1.0, 1.0)


def _relative(snap: Snapshot) -> np.ndarray:
    """Remembered detections in the body frame of the estimated pose (x forward, y to port)."""
    x, y, yaw = snap.pose_est
    d = snap.detections[0] - (x, y)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


class SectorsObservation:
    """Flat vector for ``MlpPolicy``: nearest remembered obstacle per bearing sector, then navigation.

    Sector ``i`` covers bearings ``[(i - 0.5) w, (i + 0.5) w)`` with ``w = 360° / sectors``, counter-
    clockwise from dead ahead; its value is the nearest range over the sonar range, 1 when empty.
    """

    def __init__(self, config: EnvConfig) -> None:
        self.n = config.observation.sectors
        self.range = config.sonar.range
        self.nav = _Nav(config)

    def space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, (self.n + len(NAV_FIELDS),), np.float32)

    def sectors(self, snap: Snapshot) -> np.ndarray:
        out = np.ones(self.n, dtype=np.float32)
        xy = snap.detections[0]
        if len(xy):
            x, y, yaw = snap.pose_est
            dx, dy = xy[:, 0] - x, xy[:, 1] - y
            # Sector of the bearing relative to the heading, sector 0 centred dead ahead.
            width = 2 * math.pi / self.n
            index = np.floor((np.arctan2(dy, dx) - (yaw - width / 2)) / width).astype(int) % self.n
            np.minimum.at(out, index, np.minimum(np.hypot(dx, dy) / self.range, 1.0))
        return out

    def observe(self, snap: Snapshot) -> np.ndarray:
        return np.concatenate([self.sectors(snap), self.nav.observe(snap)])


class ImageObservation:
    """Dict for ``MultiInputPolicy``: the polar sonar image (1, head positions, bins) and navigation."""

    def __init__(self, config: EnvConfig) -> None:
        self.shape = (1, len(config.sonar.head_angles), config.sonar.bins)
        self.nav = _Nav(config)

    def space(self) -> spaces.Dict:
        return spaces.Dict(
            {"image": spaces.Box(0, 255, self.shape, np.uint8), "nav": self.nav.space()}
        )

    def observe(self, snap: Snapshot) -> dict[str, np.ndarray]:
        return {"image": snap.image[None].copy(), "nav": self.nav.observe(snap)}


class DictObservation:
    """Everything: sectors, navigation, image, the padded detection list and the last step's beams.

    Also carries ``pose`` (estimated x, y [m], yaw [rad]) and ``goal`` (x, y, radius [m]) in the
    navigation frame, so a planner can keep its own map.
    """

    def __init__(self, config: EnvConfig, max_beams: int) -> None:
        self.sectors = SectorsObservation(config)
        self.image = ImageObservation(config)
        self.max_det = config.observation.max_detections
        self.max_beams = max_beams
        self.mount = config.vehicle.sonar_mount
        self.range = config.sonar.range
        self.bin_length = config.sonar.bin_length

    def space(self) -> spaces.Dict:
        big = 1e5
        return spaces.Dict(
            {
                "sectors": spaces.Box(0.0, 1.0, (self.sectors.n,), np.float32),
                "nav": self.sectors.nav.space(),
                "image": spaces.Box(0, 255, self.image.shape, np.uint8),
                "detections": spaces.Box(-big, big, (self.max_det, len(DETECTION_FIELDS)), np.float32),
                "detections_count": spaces.Box(0.0, float(self.max_det), (1,), np.float32),
                "beams": spaces.Box(-big, big, (self.max_beams, len(BEAM_FIELDS)), np.float32),
                "pose": spaces.Box(-big, big, (3,), np.float32),
                "goal": spaces.Box(-big, big, (3,), np.float32),
            }
        )

    def observe(self, snap: Snapshot) -> dict[str, np.ndarray]:
        det = np.zeros((self.max_det, len(DETECTION_FIELDS)), dtype=np.float32)
        _, times, intensity = snap.detections
        n = min(len(times), self.max_det)
        if n:
            rel = _relative(snap)
            # The nearest detections matter most when the list must be cut.
            keep = np.argsort(np.hypot(rel[:, 0], rel[:, 1]), kind="stable")[:n]
            det[:n, :2] = rel[keep]
            det[:n, 2] = snap.time - times[keep]
            det[:n, 3] = intensity[keep] / 255.0
        x, y, yaw = snap.pose_est
        return {
            "sectors": self.sectors.sectors(snap),
            "nav": self.sectors.nav.observe(snap),
            "image": snap.image[None].copy(),
            "detections": det,
            "detections_count": np.array([n], dtype=np.float32),
            "beams": self._beams(snap.pings),
            "pose": np.array([x, y, math.remainder(yaw, 2 * math.pi)], dtype=np.float32),
            "goal": np.array(snap.goal, dtype=np.float32),
        }


    def _beams(self, pings: Pings | None) -> np.ndarray:
        """The last step's pings in the navigation frame: sonar x, y, bearing, free range, valid."""
        out = np.zeros((self.max_beams, len(BEAM_FIELDS)), dtype=np.float32)
        if pings is None:
            return out
        m = min(len(pings.time), self.max_beams)
        pose = pings.pose_est[:m]
        out[:m, 0] = pose[:, 0] + self.mount * np.cos(pose[:, 2])
        out[:m, 1] = pose[:, 1] + self.mount * np.sin(pose[:, 2])
        out[:m, 2] = pose[:, 2] + pings.angle[:m]
        # Free up to the nearest detection of the beam, else out to the full range.
        free = np.full(len(pings.time), self.range)
        np.minimum.at(free, pings.beam, (pings.bin + 0.5) * self.bin_length)
        out[:m, 3] = free[:m]
        out[:m, 4] = 1.0
        return out


def make_observation(config: EnvConfig, max_beams: int) -> Observation:
    """The observation type named by ``config.obs_mode``."""
    if config.obs_mode == "sectors":
        return SectorsObservation(config)
    if config.obs_mode == "image":
        return ImageObservation(config)
    return DictObservation(config, max_beams)
