"""Memory of the sonar: its detections, formed into a scan with the dead-reckoned pose of each ping, and
the occupancy grid its beams paint (what the ``costmap`` observation shows)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from sparus_gym.config import ConfigError, MemoryConfig
from sparus_gym.jit import plain
from sparus_gym.sim.sonar import Pings

__all__ = ["FREE", "OCCUPIED", "UNKNOWN", "DetectionMemory", "GridState", "MemoryState", "OccupancyGrid"]

UNKNOWN, FREE, OCCUPIED = 0, 1, 2
MAX_GRID_CELLS = 4_000_000  # per env: 1000 m x 1000 m at 0.5 m


class MemoryState(NamedTuple):
    """The ring buffers of a :class:`DetectionMemory` as the kernels read and write them: one row per env."""

    xy: np.ndarray  # (n, capacity, 2) navigation-frame position [m]
    origin: np.ndarray  # (n, capacity, 2) where the sonar saw it from [m]
    time: np.ndarray  # (n, capacity) ping time [s], -inf in a slot never filled
    intensity: np.ndarray  # (n, capacity) uint8
    next: np.ndarray  # (n,) slot the next detection goes to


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
        #: The arrays above as the kernels take them.
        self.state = MemoryState(self.xy, self.origin, self.time, self.intensity, self.next)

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
        _add(env, xy, origin, time, intensity, plain(self.state))

    def add_detections(self, pings: Pings, ranges: np.ndarray, mount: float) -> np.ndarray:
        """Place and store the detections of ``pings`` (ping ``beam`` and range bin ``bin`` of each),
        bin ``b`` lying ``ranges[b]`` metres along the head angle of a sonar ``mount`` metres ahead of
        the estimated vehicle pose of its ping.

        Returns:
            The detections' positions [m].
        """
        xy = np.empty((len(pings.beam), 2))
        _place(pings.env, pings.pose_est, pings.angle, pings.time, pings.intensity, (pings.beam, pings.bin), ranges,
               mount, xy, plain(self.state))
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
def _place(env, pose, angle, time, intensity, detections, ranges, mount, xy, memory):  # pragma: no cover - compiled
    """Place the ``detections`` (ping and range bin of each) of the pings ``env`` … ``intensity`` into
    ``xy`` and store them in ``memory`` (:class:`MemoryState`); see :meth:`DetectionMemory.add_detections`."""
    beam, bins = detections
    origin = np.empty((beam.shape[0], 2))
    for j in range(beam.shape[0]):
        p = beam[j]
        c, s = math.cos(pose[p, 2]), math.sin(pose[p, 2])
        origin[j, 0], origin[j, 1] = pose[p, 0] + mount * c, pose[p, 1] + mount * s
        c, s = math.cos(pose[p, 2] + angle[p]), math.sin(pose[p, 2] + angle[p])
        xy[j, 0], xy[j, 1] = origin[j, 0] + ranges[bins[j]] * c, origin[j, 1] + ranges[bins[j]] * s
    _add(env[beam], xy, origin, time[beam], intensity[beam, bins], memory)


@njit(cache=True)
def _add(env, xy, origin, time, intensity, memory):  # pragma: no cover - compiled
    """Store detections in ``memory`` (:class:`MemoryState`); see :meth:`DetectionMemory.add`."""
    memory = MemoryState(*memory)
    m_xy, m_origin, m_time, m_intensity, m_next = memory.xy, memory.origin, memory.time, memory.intensity, memory.next
    capacity = m_time.shape[1]
    for j in range(env.shape[0]):
        e = env[j]
        slot = m_next[e]
        m_xy[e, slot, 0], m_xy[e, slot, 1] = xy[j, 0], xy[j, 1]
        m_origin[e, slot, 0], m_origin[e, slot, 1] = origin[j, 0], origin[j, 1]
        m_time[e, slot], m_intensity[e, slot] = time[j], intensity[j]
        m_next[e] = (slot + 1) % capacity


class GridState(NamedTuple):
    """An :class:`OccupancyGrid` as the kernels read and write it: one row per env."""

    resolution: float  # cell size [m]
    cells: np.ndarray  # (n, rows, columns) uint8: UNKNOWN, FREE or OCCUPIED
    shape: np.ndarray  # (n, 2) each env's own rows and columns
    changes: np.ndarray  # (n,) cells whose state changed, counted over the grid's life


class OccupancyGrid:
    """What the sonar has seen of each env's operating area, cell by cell, in the navigation frame:
    unknown, free (a beam passed through it) or occupied (a detection lies in it). Kept for the whole
    episode, as move_base's obstacle layer keeps its marks, and painted as that layer does: each beam
    clears the cells it crossed as far as it showed open water (short of its nearest detection, or of
    where its echo fell into shadow: a wall at grazing incidence or inside the ring-down gives no
    detection, yet no beam sees through it), then its detections are marked. An occupied cell is
    cleared only by a beam that passes within a quarter cell of its centre: a beam that grazes a
    column in a gap of a breakwater row must not wipe the column out.

    Args:
        resolution: Cell size [m].
        n: Number of envs.
    """

    def __init__(self, resolution: float, n: int = 1) -> None:
        self.resolution = resolution
        self.cells = np.zeros((n, 1, 1), dtype=np.uint8)  # (envs, rows, columns); row i spans y in [i r, (i + 1) r)
        self.shape = np.ones((n, 2), dtype=np.int64)  # each env's own rows and columns (the array fits the largest)
        self.changes = np.zeros(n, dtype=np.int64)  # cells whose state changed, counted over the grid's life

    @property
    def state(self) -> GridState:
        """The grid's arrays as the kernels take them (``cells`` grows with the largest area)."""
        return GridState(self.resolution, self.cells, self.shape, self.changes)

    def reset(self, row: int, area: tuple[float, float]) -> None:
        """Forget env ``row``'s grid and size it to an operating area ``(width, height)`` [m]."""
        ny, nx = (max(1, math.ceil(v / self.resolution - 1e-9)) for v in (area[1], area[0]))
        if ny * nx > MAX_GRID_CELLS:
            raise ConfigError(f"an operating area of {area[0]:g} m x {area[1]:g} m takes {ny * nx:,} occupancy cells "
                              f"of {self.resolution:g} m, more than {MAX_GRID_CELLS:,}: raise "
                              "observation.grid_resolution")
        if ny > self.cells.shape[1] or nx > self.cells.shape[2]:
            grown = np.zeros((len(self.cells), max(ny, self.cells.shape[1]), max(nx, self.cells.shape[2])), np.uint8)
            grown[:, : self.cells.shape[1], : self.cells.shape[2]] = self.cells
            self.cells = grown
        self.cells[row] = UNKNOWN
        self.shape[row] = ny, nx
        self.changes[row] += 1

    def add_pings(self, pings: Pings, ranges: np.ndarray, sonar_range: float, mount: float,
                  detections: np.ndarray) -> None:
        """Paint the beams of ``pings`` (sonar ``mount`` metres ahead of each ping's estimated pose, its
        detections at bins whose centres lie ``ranges`` metres out, ``sonar_range`` the full range) and
        mark their ``detections`` (positions [m], one per entry of ``pings.beam``)."""
        _paint(pings.env, pings.pose_est, pings.angle, pings.free_ranges(ranges, sonar_range), mount,
               pings.env[pings.beam], detections, plain(self.state))


@njit(cache=True)
def _paint(env, pose, angle, free, mount, det_env, det_xy, grid):  # pragma: no cover - compiled
    """Paint the beams and mark the detections into ``grid`` (:class:`GridState`); see
    :meth:`OccupancyGrid.add_pings`."""
    grid = GridState(*grid)
    res, cells, shape, changes = grid.resolution, grid.cells, grid.shape, grid.changes
    for p in range(env.shape[0]):
        e = env[p]
        ny, nx = shape[e, 0], shape[e, 1]
        ox, oy = pose[p, 0] + mount * math.cos(pose[p, 2]), pose[p, 1] + mount * math.sin(pose[p, 2])
        dx, dy = math.cos(pose[p, 2] + angle[p]), math.sin(pose[p, 2] + angle[p])
        # Samples every half cell, stopping a cell short of the detection: its own cell is marked below.
        last_i, last_j = -1, -1
        for k in range(int((free[p] - res) / (0.5 * res)) + 1):
            t = k * 0.5 * res
            j, i = math.floor((ox + t * dx) / res), math.floor((oy + t * dy) / res)
            if (i == last_i and j == last_j) or not (0 <= i < ny and 0 <= j < nx):
                continue
            last_i, last_j = i, j
            if cells[e, i, j] == OCCUPIED:
                # Distance from the cell's centre to the beam's line.
                cx, cy = (j + 0.5) * res - ox, (i + 0.5) * res - oy
                if abs(cx * dy - cy * dx) >= 0.25 * res:
                    continue
            if cells[e, i, j] != FREE:
                cells[e, i, j] = FREE
                changes[e] += 1
    for d in range(det_env.shape[0]):
        e = det_env[d]
        j, i = math.floor(det_xy[d, 0] / res), math.floor(det_xy[d, 1] / res)
        if 0 <= i < shape[e, 0] and 0 <= j < shape[e, 1] and cells[e, i, j] != OCCUPIED:
            cells[e, i, j] = OCCUPIED
            changes[e] += 1
