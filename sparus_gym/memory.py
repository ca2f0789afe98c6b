"""Memory of sonar detections, formed into a scan with the dead-reckoned pose of each ping."""

from __future__ import annotations

import numpy as np

from .config import MemoryConfig

__all__ = ["DetectionMemory"]


class DetectionMemory:
    """Detections in the navigation (dead-reckoned) frame, forgotten after ``lifetime`` seconds.

    Each detection is placed with the estimated pose of its own ping (motion compensation), so a
    sweep taken while the vehicle moves still lines up — up to the navigation drift. A ring buffer of
    ``capacity`` entries: when full, the oldest detections are overwritten first.

    Args:
        config: Lifetime and capacity.
    """

    def __init__(self, config: MemoryConfig) -> None:
        self.lifetime = config.lifetime
        self.capacity = config.capacity
        self._xy = np.zeros((config.capacity, 2))
        self._origin = np.zeros((config.capacity, 2))
        self._time = np.full(config.capacity, -np.inf)
        self._intensity = np.zeros(config.capacity, dtype=np.uint8)
        self._next = 0
        self._stored = 0

    def add(self, xy: np.ndarray, origin: np.ndarray, time: np.ndarray, intensity: np.ndarray) -> None:
        """Store new detections: navigation-frame positions and the sonar positions they were seen
        from [m], ping times [s], intensities."""
        n = len(time)
        if n == 0:
            return
        if n > self.capacity:
            keep = slice(n - self.capacity, n)
            xy, origin, time, intensity, n = xy[keep], origin[keep], time[keep], intensity[keep], self.capacity
        slots = (self._next + np.arange(n)) % self.capacity
        self._xy[slots], self._origin[slots] = xy, origin
        self._time[slots], self._intensity[slots] = time, intensity
        self._next = (self._next + n) % self.capacity
        self._stored = min(self._stored + n, self.capacity)

    def recent(self, now: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, times and intensities of the detections younger than the lifetime at ``now``."""
        if self._stored == 0:
            return self._xy[:0], self._time[:0], self._intensity[:0]
        keep = self._time > now - self.lifetime
        return self._xy[keep], self._time[keep], self._intensity[keep]

    def origins(self, now: float) -> np.ndarray:
        """Where the sonar was when it saw each of :meth:`recent`'s detections, in the same order."""
        return self._origin[self._time > now - self.lifetime] if self._stored else self._origin[:0]
