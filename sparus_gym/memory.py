"""Memory of sonar detections, formed into a scan with the dead-reckoned pose of each ping."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .config import MemoryConfig

__all__ = ["DetectionMemory"]


class DetectionMemory:
    """Detections of ``n`` envs in their navigation (dead-reckoned) frames, forgotten after
    ``lifetime`` seconds.

    Each detection is placed with the estimated pose of its own ping (motion compensation), so a
    sweep taken while the vehicle moves still lines up — up to the navigation drift. Each env has a
    ring buffer of ``capacity`` entries: when full, the oldest detections are overwritten first.

    Args:
        config: Lifetime and capacity.
        n: Number of envs.
    """

    def __init__(self, config: MemoryConfig, n: int = 1) -> None:
        self.lifetime = config.lifetime
        self.capacity = config.capacity
        self.xy = np.zeros((n, config.capacity, 2))  # navigation-frame position [m]
        self.origin = np.zeros((n, config.capacity, 2))  # where the sonar saw it from [m]
        self.time = np.full((n, config.capacity), -np.inf)  # ping time [s]
        self.intensity = np.zeros((n, config.capacity), dtype=np.uint8)
        self.next = np.zeros(n, dtype=np.int64)  # slot the next detection goes to

    def reset(self, row: int) -> None:
        """Forget everything env ``row`` saw."""
        self.time[row] = -np.inf
        self.next[row] = 0

    def add(
        self,
        xy: np.ndarray,
        origin: np.ndarray,
        time: np.ndarray,
        intensity: np.ndarray,
        env: np.ndarray | None = None,
    ) -> None:
        """Store new detections: navigation-frame positions and the sonar positions they were seen
        from [m], ping times [s], intensities, and the env of each (all env 0 if None)."""
        if env is None:
            env = np.zeros(len(time), dtype=np.int64)
        _add(env, xy, origin, time, intensity, self.xy, self.origin, self.time, self.intensity, self.next)

    def add_detections(
        self,
        env: np.ndarray,
        pose: np.ndarray,
        angle: np.ndarray,
        ranges: np.ndarray,
        mount: float,
        time: np.ndarray,
        intensity: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Place and store detections seen at ``ranges`` [m] along head ``angle`` [rad] by sonars
        ``mount`` metres ahead of the vehicle poses ``pose`` (x, y, yaw) of their pings.

        Returns:
            The detections' positions and the sonar positions they were seen from [m].
        """
        xy, origin = np.empty((len(env), 2)), np.empty((len(env), 2))
        _place(pose, angle, ranges, mount, xy, origin)
        self.add(xy, origin, time, intensity, env)
        return xy, origin

    def _live(self, now: float, row: int) -> np.ndarray:
        return self.time[row] > now - self.lifetime

    def recent(self, now: float, row: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, times and intensities of env ``row``'s detections younger than the lifetime at
        ``now``, in slot order."""
        keep = self._live(now, row)
        return self.xy[row, keep], self.time[row, keep], self.intensity[row, keep]

    def origins(self, now: float, row: int = 0) -> np.ndarray:
        """Where the sonar was when it saw each of :meth:`recent`'s detections, in the same order."""
        return self.origin[row, self._live(now, row)]


@njit(cache=True)
def _place(pose, angle, ranges, mount, xy, origin):  # pragma: no cover - compiled
    for j in range(pose.shape[0]):
        c, s = math.cos(pose[j, 2]), math.sin(pose[j, 2])
        origin[j, 0], origin[j, 1] = pose[j, 0] + mount * c, pose[j, 1] + mount * s
        c, s = math.cos(pose[j, 2] + angle[j]), math.sin(pose[j, 2] + angle[j])
        xy[j, 0], xy[j, 1] = origin[j, 0] + ranges[j] * c, origin[j, 1] + ranges[j] * s


@njit(cache=True)
def _add(env, xy, origin, time, intensity, m_xy, m_origin, m_time, m_intensity, m_next):  # pragma: no cover
    capacity = m_time.shape[1]
    for j in range(env.shape[0]):
        e = env[j]
        slot = m_next[e]
        m_xy[e, slot, 0], m_xy[e, slot, 1] = xy[j, 0], xy[j, 1]
        m_origin[e, slot, 0], m_origin[e, slot, 1] = origin[j, 0], origin[j, 1]
        m_time[e, slot], m_intensity[e, slot] = time[j], intensity[j]
        m_next[e] = (slot + 1) % capacity
