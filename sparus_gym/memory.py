"""Memory of sonar detections, formed into a scan with the dead-reckoned pose of each ping."""

from __future__ import annotations

import numpy as np

from .config import MemoryConfig

__all__ = ["DetectionMemory"]


class DetectionMemory:
    """Detections in the navigation (dead-reckoned) frame, forgotten after ``lifetime`` seconds.

    Each detection is placed with the estimated pose of its own ping (motion compensation), so a
    sweep taken while the vehicle moves still lines up — up to the navigation drift.

    Args:
        config: Lifetime and capacity.
    """

    def __init__(self, config: MemoryConfig) -> None:
        self.lifetime = config.lifetime
        self.capacity = config.capacity
        self.xy = np.zeros((0, 2))
        self.time = np.zeros(0)
        self.intensity = np.zeros(0, dtype=np.uint8)

    def __len__(self) -> int:
        return len(self.time)

    def add(self, xy: np.ndarray, time: np.ndarray, intensity: np.ndarray) -> None:
        """Store new detections (navigation-frame positions [m], ping times [s], intensities)."""
        if len(time) == 0:
            return
        self.xy = np.concatenate([self.xy, xy])[-self.capacity :]
        self.time = np.concatenate([self.time, time])[-self.capacity :]
        self.intensity = np.concatenate([self.intensity, intensity])[-self.capacity :]

    def forget(self, now: float) -> None:
        """Drop detections older than the lifetime."""
        keep = self.time > now - self.lifetime
        if not keep.all():
            self.xy, self.time, self.intensity = self.xy[keep], self.time[keep], self.intensity[keep]
