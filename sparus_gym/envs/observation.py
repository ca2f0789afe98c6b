"""Observation types, one per ``obs_mode`` (:data:`OBSERVATION_TYPES`); each has ``space()`` and
``observe(snapshot)``, and declares in ``needs`` what it reads beyond what every simulation keeps.

Everything here comes from what the vehicle itself knows: the navigation estimate, the sonar and
the detector. Nothing reads the true map, so a scripted baseline that uses an observation sees
exactly what a learned policy may see. ``observe`` works on a batch: every array it returns has a
leading env axis; ``space()`` is the space of one env's observation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
from gymnasium import spaces
from numba import njit

from sparus_gym.config import EnvConfig
from sparus_gym.planning.arcs import Arcs
from sparus_gym.planning.route import ROUTE_FIELDS, RoutePlanner
from sparus_gym.sim.memory import FREE, OCCUPIED, DetectionMemory, OccupancyGrid
from sparus_gym.sim.sonar import Pings

__all__ = [
    "BEAM_FIELDS",
    "DETECTION_FIELDS",
    "DRIFT_FIELDS",
    "NAV_FIELDS",
    "OBSERVATION_TYPES",
    "CostmapDriftObservation",
    "CostmapObservation",
    "DictObservation",
    "ImageObservation",
    "Needs",
    "Observation",
    "ObservationType",
    "RouteArcsObservation",
    "RouteObservation",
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

#: Fields the ``costmap-drift`` and ``sectors-route`` modes append to the navigation vector.
DRIFT_FIELDS = (
    "drift_surge",  # estimated current along the estimated heading / max_surge (navigation.CurrentEstimator)
    "drift_sway",  # and across it, to port
)

#: Columns of the ``beams`` array of the ``dict`` mode (one row per ping of the last step).
BEAM_FIELDS = ("x", "y", "bearing", "free_range", "valid", "detection_range")
#: Columns of the ``detections`` array of the ``dict`` mode.
DETECTION_FIELDS = ("x", "y", "age", "intensity")


@dataclass(slots=True)
class Snapshot:
    """What the vehicles of a batch know after a step, each in its navigation frame; rows are envs."""

    pose_est: np.ndarray  # (N, 3) x, y [m], yaw [rad]
    velocity_est: np.ndarray  # (N, 3) DVL u, v [m/s], gyro r [rad/s]
    goal: np.ndarray  # (N, 3) goal x, y, radius [m] (known mission target)
    area: np.ndarray  # (N, 2) width and height of the operating area [0, w] x [0, h] [m] (known mission bounds)
    head_angle: np.ndarray  # (N,) where the sonar head points now (its next ping's), from the bow [rad]
    prev_action: np.ndarray  # (N, 2) last clipped action
    time: np.ndarray  # (N,) [s]
    image: np.ndarray  # (N, head positions, bins) uint8, latest beam at each head position
    memory: DetectionMemory  # remembered detections
    pings: Pings | None  # the pings of the last step (all envs) and their detections
    occupancy: OccupancyGrid | None = None  # what the beams painted (kept for the costmap modes only)
    current_est: np.ndarray | None = None  # (N, 2) world-frame current estimate [m/s] (the drift modes only)
    route: RoutePlanner | None = None  # cost-to-goal fields planned on the occupancy grid (``sectors-route`` only)
    dvl_lock: np.ndarray | None = None  # (N,) bool: the DVL has bottom lock (None: always)


class Observation(Protocol):
    """An observation type."""

    def space(self) -> spaces.Space:
        """The observation space of one env."""
        ...

    def observe(self, snap: Snapshot) -> Any:
        """The observations of the batch ``snap``, with a leading env axis."""
        ...


@dataclass(frozen=True)
class Needs:
    """What an observation type reads of the simulation beyond what every simulation keeps: the
    simulation builds each only for a type that asks for it, as each costs time every step."""

    grid: bool = False  # the occupancy grid the beams paint (Snapshot.occupancy)
    route: bool = False  # the route planned on that grid (Snapshot.route); needs the grid
    drift: bool = False  # the current's estimate from the DVL (Snapshot.current_est)

    def __post_init__(self) -> None:
        if self.route and not self.grid:
            raise ValueError("the route is planned on the occupancy grid: a type that needs it needs the grid")


class ObservationType:
    """Base of the observation types: what a type needs (:class:`Needs`), and how the simulation makes one."""

    needs: ClassVar[Needs] = Needs()

    def __init__(self, config: EnvConfig) -> None:
        self.config = config

    @classmethod
    def make(cls, config: EnvConfig, max_beams: int) -> ObservationType:
        """An observation of this type for ``config``, whose steps hold up to ``max_beams`` pings."""
        return cls(config)

    def space(self) -> spaces.Space:
        """The observation space of one env."""
        raise NotImplementedError

    def observe(self, snap: Snapshot) -> Any:
        """The observations of the batch ``snap``, with a leading env axis."""
        raise NotImplementedError


class _Nav:
    def __init__(self, config: EnvConfig, drift: bool = False) -> None:
        self.scales = np.array([config.observation.goal_scale, config.vehicle.max_surge, config.vehicle.max_yaw_rate])
        self.drift = drift
        self.size = len(NAV_FIELDS) + (len(DRIFT_FIELDS) if drift else 0)

    def space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, (self.size,), np.float32)

    def observe(self, snap: Snapshot, out: np.ndarray | None = None) -> np.ndarray:
        """The navigation vectors of the batch, written into ``out`` (N, size) if given."""
        if out is None:
            out = np.empty((len(snap.time), self.size), dtype=np.float32)
        n = len(NAV_FIELDS)
        _nav(snap.pose_est, snap.goal, snap.velocity_est, snap.head_angle, snap.prev_action, self.scales, out[:, :n])
        if self.drift:
            assert snap.current_est is not None, "the drift modes need the simulation's current estimate"
            _drift(snap.pose_est, snap.current_est, self.scales[1], out[:, n:])
        return out


@njit(cache=True)
def _drift(pose, current, scale, out):  # pragma: no cover - compiled
    for i in range(out.shape[0]):
        c, s = math.cos(pose[i, 2]), math.sin(pose[i, 2])
        out[i, 0] = min(max((c * current[i, 0] + s * current[i, 1]) / scale, -1.0), 1.0)
        out[i, 1] = min(max((-s * current[i, 0] + c * current[i, 1]) / scale, -1.0), 1.0)


@njit(cache=True)
def _nav(pose, goal, velocity, head_angle, prev_action, scales, out):  # pragma: no cover - compiled
    for i in range(out.shape[0]):
        dx, dy = goal[i, 0] - pose[i, 0], goal[i, 1] - pose[i, 1]
        bearing = math.atan2(dy, dx) - pose[i, 2]
        out[i, 0] = math.hypot(dx, dy) / scales[0]
        out[i, 1], out[i, 2] = math.sin(bearing), math.cos(bearing)
        out[i, 3], out[i, 4] = velocity[i, 0] / scales[1], velocity[i, 1] / scales[1]
        out[i, 5] = velocity[i, 2] / scales[2]
        out[i, 6], out[i, 7] = math.sin(head_angle[i]), math.cos(head_angle[i])
        out[i, 8], out[i, 9] = prev_action[i, 0], prev_action[i, 1]
    np.clip(out, -1.0, 1.0, out)


class SectorsObservation(ObservationType):
    """Flat vector for ``MlpPolicy``: nearest remembered obstacle per bearing sector, then navigation.

    Sector ``i`` covers bearings ``[(i - 0.5) w, (i + 0.5) w)`` with ``w = 360° / sectors``, counter-
    clockwise from dead ahead; its value is the nearest range over the sonar range, 1 when empty.
    """

    def __init__(self, config: EnvConfig) -> None:
        super().__init__(config)
        self.n = config.observation.sectors
        self.range = config.sonar.range
        self.nav = _Nav(config)

    def space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, (self.n + self.nav.size,), np.float32)

    def sectors(self, snap: Snapshot, out: np.ndarray | None = None) -> np.ndarray:
        """The sectors of the batch, written into ``out`` (N, sectors) if given."""
        if out is None:
            out = np.empty((len(snap.time), self.n), dtype=np.float32)
        m = snap.memory
        _sectors(m.xy, m.time, snap.time - m.lifetime, snap.pose_est, self.range, out)
        return out

    def observe(self, snap: Snapshot) -> np.ndarray:
        out = np.empty((len(snap.time), self.n + self.nav.size), dtype=np.float32)
        self.sectors(snap, out[:, : self.n])
        self.nav.observe(snap, out[:, self.n :])
        return out


@njit(cache=True)
def _sectors(xy, time, oldest, pose, max_range, out):  # pragma: no cover - compiled
    n = out.shape[1]
    width = 2 * math.pi / n
    for i in range(out.shape[0]):
        out[i, :] = 1.0
        x, y, yaw = pose[i, 0], pose[i, 1], pose[i, 2]
        for j in range(time.shape[1]):
            if time[i, j] <= oldest[i]:
                continue
            dx, dy = xy[i, j, 0] - x, xy[i, j, 1] - y
            # Sector of the bearing relative to the heading, sector 0 centred dead ahead.
            k = math.floor((math.atan2(dy, dx) - (yaw - width / 2)) / width) % n
            out[i, k] = min(out[i, k], min(math.hypot(dx, dy) / max_range, 1.0))


class ImageObservation(ObservationType):
    """Dict for ``MultiInputPolicy``: the polar sonar image (1, head positions, bins) and navigation."""

    def __init__(self, config: EnvConfig) -> None:
        super().__init__(config)
        self.shape = (1, len(config.sonar.head_positions), config.sonar.bins)
        self.nav = _Nav(config)

    def space(self) -> spaces.Dict:
        return spaces.Dict({"image": spaces.Box(0, 255, self.shape, np.uint8), "nav": self.nav.space()})

    def observe(self, snap: Snapshot) -> dict[str, np.ndarray]:
        return {"image": snap.image[:, None].copy(), "nav": self.nav.observe(snap)}


class DictObservation(ObservationType):
    """Everything: sectors, navigation, image, the padded detection list and the last step's beams.

    Also carries ``pose`` (estimated x, y [m], yaw [rad]), ``goal`` (x, y, radius [m]) and ``area``
    (the operating area's width and height: leaving ``[0, w] x [0, h]`` ends the episode) in the
    navigation frame, so a planner can keep its own map. Goal and area are mission knowledge, given
    to the vehicle before it starts; the obstacles are not. ``dvl_lock`` is 1 while the DVL has bottom
    lock and 0 while the navigator dead-reckons on its last reading (``navigation.dropout_fraction``).
    """

    def __init__(self, config: EnvConfig, max_beams: int) -> None:
        super().__init__(config)
        self.sectors = SectorsObservation(config)
        self.image = ImageObservation(config)
        self.max_det = config.observation.max_detections
        self.max_beams = max_beams
        self.mount = config.vehicle.sonar_mount
        self.range = config.sonar.range
        self.centres = (np.arange(config.sonar.bins) + 0.5) * config.sonar.bin_length  # range of each bin [m]

    @classmethod
    def make(cls, config: EnvConfig, max_beams: int) -> ObservationType:
        return cls(config, max_beams)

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
                "area": spaces.Box(0.0, big, (2,), np.float32),
                "dvl_lock": spaces.Box(0.0, 1.0, (1,), np.float32),
            }
        )

    def observe(self, snap: Snapshot) -> dict[str, np.ndarray]:
        n = len(snap.time)
        det = np.zeros((n, self.max_det, len(DETECTION_FIELDS)), dtype=np.float32)
        count = np.zeros((n, 1), dtype=np.float32)
        for i in range(n):
            xy, times, intensity = snap.memory.recent(float(snap.time[i]), i)
            k = min(len(times), self.max_det)
            count[i] = k
            if k:
                rel = _relative(xy, snap.pose_est[i])
                # The nearest detections matter most when the list must be cut.
                keep = np.argsort(np.hypot(rel[:, 0], rel[:, 1]), kind="stable")[:k]
                det[i, :k, :2] = rel[keep]
                det[i, :k, 2] = snap.time[i] - times[keep]
                det[i, :k, 3] = intensity[keep] / 255.0
        pose = snap.pose_est.astype(np.float32)
        pose[:, 2] = [math.remainder(yaw, 2 * math.pi) for yaw in snap.pose_est[:, 2].tolist()]
        return {
            "sectors": self.sectors.sectors(snap),
            "nav": self.sectors.nav.observe(snap),
            "image": snap.image[:, None].copy(),
            "detections": det,
            "detections_count": count,
            "beams": self._beams(snap.pings, n),
            "pose": pose,
            "goal": snap.goal.astype(np.float32),
            "area": snap.area.astype(np.float32),
            "dvl_lock": (np.ones((n, 1), dtype=np.float32) if snap.dvl_lock is None
                         else snap.dvl_lock.astype(np.float32)[:, None]),
        }

    def _beams(self, pings: Pings | None, n: int) -> np.ndarray:
        """Each env's pings of the last step in its navigation frame: sonar x, y, bearing, how far it
        showed open water, valid, and the range of its nearest detection (0: none)."""
        out = np.zeros((n, self.max_beams, len(BEAM_FIELDS)), dtype=np.float32)
        if pings is None or len(pings) == 0:
            return out
        hit = pings.detection_ranges(self.centres)
        free = pings.free_ranges(self.centres, self.range, hit)
        first = np.searchsorted(pings.env, np.arange(n))
        slot = np.arange(len(pings.env)) - first[pings.env]
        keep = slot < self.max_beams
        env, slot, pose = pings.env[keep], slot[keep], pings.pose_est[keep]
        out[env, slot, 0] = pose[:, 0] + self.mount * np.cos(pose[:, 2])
        out[env, slot, 1] = pose[:, 1] + self.mount * np.sin(pose[:, 2])
        out[env, slot, 2] = pose[:, 2] + pings.angle[keep]
        out[env, slot, 3] = free[keep]
        out[env, slot, 4] = 1.0
        out[env, slot, 5] = hit[keep]
        return out


class CostmapObservation(ObservationType):
    """Dict for ``MultiInputPolicy``: a heading-up view of the occupancy grid around the vehicle, and
    navigation. The grid keeps everything the sonar has seen this episode (:class:`~sparus_gym.sim.memory.
    OccupancyGrid`), where the detection memory of the other modes forgets after ``memory.lifetime``:
    it is the knowledge a move_base costmap plans on, without the plan.

    ``costmap`` is ``(2, c, c)`` uint8 with ``c = observation.costmap_cells`` cells of
    ``observation.costmap_resolution`` metres: channel 0 is 255 where an occupied cell or the outside of
    the operating area (leaving it ends the episode) lies under the view's cell, channel 1 is 255 where
    a beam has cleared it and nothing occupied does; both 0 where nothing is known. Row 0 lies ahead, at
    the far edge, column 0 to port; the vehicle is at the centre. Each view cell reads the grid at four
    points, a quarter of a cell from its centre, so that a pile smaller than it still shows.

    The ``costmap-drift`` mode (:class:`CostmapDriftObservation`) appends :data:`DRIFT_FIELDS` to ``nav``.
    """

    needs = Needs(grid=True)

    def __init__(self, config: EnvConfig) -> None:
        super().__init__(config)
        o = config.observation
        self.cells, self.resolution = o.costmap_cells, o.costmap_resolution
        self.nav = _Nav(config, drift=self.needs.drift)

    def space(self) -> spaces.Dict:
        return spaces.Dict({"costmap": spaces.Box(0, 255, (2, self.cells, self.cells), np.uint8),
                            "nav": self.nav.space()})

    def observe(self, snap: Snapshot) -> dict[str, np.ndarray]:
        grid = snap.occupancy
        assert grid is not None, "the costmap mode needs the simulation's occupancy grid"
        out = np.empty((len(snap.time), 2, self.cells, self.cells), dtype=np.uint8)
        _view(grid.cells, grid.shape, grid.resolution, snap.pose_est, snap.area, self.resolution, out)
        return {"costmap": out, "nav": self.nav.observe(snap)}


class CostmapDriftObservation(CostmapObservation):
    """The ``costmap`` observation with :data:`DRIFT_FIELDS` appended to ``nav``: the current estimated
    from the DVL's sway over ground over the last ``observation.drift_time_constant`` seconds
    (:class:`~sparus_gym.sim.navigation.CurrentEstimator`, the DWA's estimate), which one reading of the
    DVL does not give."""

    needs = Needs(grid=True, drift=True)


@njit(cache=True)
def _view(cells, shape, grid_res, pose, area, res, out):  # pragma: no cover - compiled
    c = out.shape[2]
    for e in range(out.shape[0]):
        x, y, cos, sin = pose[e, 0], pose[e, 1], math.cos(pose[e, 2]), math.sin(pose[e, 2])
        ny, nx = shape[e, 0], shape[e, 1]
        for r in range(c):
            for k in range(c):
                occupied = seen = False
                for a in (-0.25, 0.25):
                    for b in (-0.25, 0.25):
                        ahead = (0.5 * c - r - 0.5 + a) * res  # body frame: x forward, y to port
                        port = (0.5 * c - k - 0.5 + b) * res
                        px, py = x + ahead * cos - port * sin, y + ahead * sin + port * cos
                        if not (0.0 <= px <= area[e, 0] and 0.0 <= py <= area[e, 1]):
                            occupied = True
                            continue
                        i, j = min(math.floor(py / grid_res), ny - 1), min(math.floor(px / grid_res), nx - 1)
                        state = cells[e, i, j]
                        occupied |= state == OCCUPIED
                        seen |= state == FREE
                out[e, 0, r, k] = 255 if occupied else 0
                out[e, 1, r, k] = 255 if seen and not occupied else 0


class RouteObservation(ObservationType):
    """Dict for ``MultiInputPolicy``: the ``sectors`` mode's sectors, the navigation vector with the
    current's estimate (:data:`DRIFT_FIELDS`), and ``route`` (:data:`ROUTE_FIELDS`): where the way to
    the goal through what the sonar has seen leads, ``observation.route_lookahead`` metres along it;
    in ``sectors-route-arcs`` (:class:`RouteArcsObservation`) also ``arcs``: the free share of each arc
    of a fan of turns (:mod:`sparus_gym.planning.arcs`), starboard to port.

    The route is planned on the occupancy grid of the ``costmap`` modes (:mod:`sparus_gym.planning.route`: navfn's
    Dijkstra with costmap_2d's inflation, unknown cells free unless beside an obstacle, as the DWA plans),
    so a learned policy gets the DWA's global plan and its current's estimate, and has to learn the rest:
    the local control. The arcs are the DWA's rollouts on the same grid, so with them it sees which
    turns are clear as the DWA's trajectory scoring does, and has to learn which to take. The sectors
    forget after ``memory.lifetime``; the route and the arcs do not.
    """

    needs = Needs(grid=True, route=True, drift=True)
    #: Whether the observation shows the fan of arcs too.
    with_arcs: ClassVar[bool] = False

    def __init__(self, config: EnvConfig) -> None:
        super().__init__(config)
        self.sectors = SectorsObservation(config)
        self.nav = _Nav(config, drift=self.needs.drift)
        self.arcs = Arcs(config.observation, config.vehicle.max_yaw_rate) if self.with_arcs else None

    def space(self) -> spaces.Dict:
        parts: dict[str, spaces.Space] = {
            "sectors": spaces.Box(0.0, 1.0, (self.sectors.n,), np.float32), "nav": self.nav.space(),
            "route": spaces.Box(-1.0, 1.0, (len(ROUTE_FIELDS),), np.float32)}
        if self.arcs is not None:
            parts["arcs"] = spaces.Box(0.0, 1.0, (self.arcs.count,), np.float32)
        return spaces.Dict(parts)

    def observe(self, snap: Snapshot) -> dict[str, np.ndarray]:
        assert snap.route is not None and snap.occupancy is not None, "the route mode needs the simulation's route"
        grid, n = snap.occupancy, len(snap.time)
        route = np.empty((n, len(ROUTE_FIELDS)), dtype=np.float32)
        snap.route.guide(snap.pose_est, snap.goal, grid.shape, route)
        obs = {"sectors": self.sectors.sectors(snap), "nav": self.nav.observe(snap), "route": route}
        if self.arcs is not None:
            assert snap.current_est is not None, "the arcs need the current's estimate"
            obs["arcs"] = self.arcs.observe(grid, snap.area, snap.pose_est, snap.velocity_est[:, 0], snap.current_est,
                                            np.empty((n, self.arcs.count), dtype=np.float32))
        return obs


class RouteArcsObservation(RouteObservation):
    """The ``sectors-route`` observation with ``arcs``, the free share of each arc of a fan of turns."""

    with_arcs = True


def _relative(xy: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Points ``xy`` in the body frame of ``pose`` (x forward, y to port)."""
    d = xy - pose[:2]
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


#: The observation type of each ``obs_mode`` (the modes of ``sparus_gym.config.OBS_MODES``, in their order).
OBSERVATION_TYPES: dict[str, type[ObservationType]] = {
    "sectors": SectorsObservation,
    "image": ImageObservation,
    "dict": DictObservation,
    "costmap": CostmapObservation,
    "costmap-drift": CostmapDriftObservation,
    "sectors-route": RouteObservation,
    "sectors-route-arcs": RouteArcsObservation,
}


def make_observation(config: EnvConfig, max_beams: int) -> ObservationType:
    """The observation type named by ``config.obs_mode``, for steps of up to ``max_beams`` pings."""
    return OBSERVATION_TYPES[config.obs_mode].make(config, max_beams)
