"""Memory of sonar detections, formed into a scan with the dead-reckoned pose of each ping."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .config import MemoryConfig
from .sonar import Pings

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

    def add_detections(self, pings: Pings, ranges: np.ndarray, mount: float) -> np.ndarray:
        """Place and store the detections of ``pings`` (ping ``beam`` and range bin ``bin`` of each),
        bin ``b`` lying ``ranges[b]`` metres along the head angle of a sonar ``mount`` metres ahead of
        the estimated vehicle pose of its ping.

        Returns:
            The detections' positions [m].
        """
        xy = np.empty((len(pings.beam), 2))
        _place(pings.env, pings.pose_est, pings.angle, pings.time, pings.intensity, pings.beam, pings.bin, ranges,
               mount, xy, self.xy, self.origin, self.time, self.intensity, self.next)
        return xy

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
def _place(env, pose, angle, time, intensity, beam, bins, ranges, mount, xy, m_xy, m_origin, m_time, m_intensity,
           m_next):  # pragma: no cover - compiled
    origin = np.empty((beam.shape[0], 2))
    for j in range(beam.shape[0]):
        p = beam[j]
        c, s = math.cos(pose[p, 2]), math.sin(pose[p, 2])
        origin[j, 0], origin[j, 1] = pose[p, 0] + mount * c, pose[p, 1] + mount * s
        c, s = math.cos(pose[p, 2] + angle[p]), math.sin(pose[p, 2] + angle[p])
        xy[j, 0], xy[j, 1] = origin[j, 0] + ranges[bins[j]] * c, origin[j, 1] + ranges[bins[j]] * s
    _add(env[beam], xy, origin, time[beam], intensity[beam, bins], m_xy, m_origin, m_time, m_intensity, m_next)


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
