"""The simulation core: ``n`` SparusMSIS worlds advanced together, one array row per env.

Data flow of one step, each stage one call over the whole batch:
action → velocity controller and thrusters (10 Hz) → pymunk world → sonar pings at their own
times and poses → detector → memory → observation. :class:`~sparus_gym.envs.SparusMSISEnv` is a
batch of one; :class:`~sparus_gym.envs.SparusMSISVectorEnv` a batch of many. Env ``i`` draws its
randomness from its own generator ``rngs[i]`` in the same order as a lone env, so a batch row
follows exactly the trajectory of a single env seeded alike.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from .config import ConfigError, EnvConfig
from .current import OceanCurrent
from .detector import make_detector
from .geometry import ObstacleBatch, ObstacleSet
from .maps import FAMILIES, TRAIN_SEED_RANGE, Map, generate_map, map_params, resolve_map
from .memory import DetectionMemory
from .navigation import DeadReckoning
from .observation import Snapshot, make_observation
from .sonar import Pings, Sonar, SonarHead
from .vehicle import SparusII
from .world import World

__all__ = ["CLEARANCE_CAP", "RESET_OPTIONS", "RenderState", "Simulation", "StepResult"]

#: True clearance is measured up to this distance [m]; farther obstacles read as this value.
CLEARANCE_CAP = 10.0
#: Keys of ``reset(options=...)``.
RESET_OPTIONS = ("map", "map_seed")


@dataclass(slots=True)
class StepResult:
    """What one step of the batch gives, one entry per env."""

    reward: np.ndarray
    rewards: dict[str, np.ndarray]  # each reward term
    success: np.ndarray
    collision: np.ndarray
    out_of_bounds: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray


@dataclass(frozen=True)
class RenderState:
    """What a picture of one env shows: filled by :meth:`Simulation.render_state`."""

    map: Map
    pose: tuple[float, float, float]  # true x, y [m], yaw [rad]
    image: np.ndarray  # (head positions, bins) latest beam at each head position
    trail: list[tuple[float, float]]  # true positions at every step [m]
    pings: Pings | None  # the last step's pings
    detections: np.ndarray  # (n, 2) remembered detections, navigation frame [m]
    new_detections: np.ndarray  # (n, 2) the last step's detections [m]
    time: float  # [s]
    goal_distance: float  # [m]
    clearance: float  # [m]
    current_speed: float  # [m/s]
    current_direction: float  # [rad]
    status: str  # "under way", "goal reached", "collision" or "out of bounds"


class _ObstacleCache:
    """Ray-casting arrays of recently used maps, so a map met again costs nothing to set up.

    Entries hold their map, so an ``id`` is never confused with that of a map since freed.
    """

    def __init__(self, hull_radius: float, size: int = 512) -> None:
        self.hull_radius = hull_radius
        self.size = size
        self._entries: OrderedDict[int, tuple[Map, ObstacleSet]] = OrderedDict()

    def __call__(self, world_map: Map) -> ObstacleSet:
        key = id(world_map)
        entry = self._entries.get(key)
        if entry is not None and entry[0] is world_map:
            self._entries.move_to_end(key)
            return entry[1]
        obstacles = ObstacleSet(world_map, self.hull_radius)
        self._entries[key] = (world_map, obstacles)
        if len(self._entries) > self.size:
            self._entries.popitem(last=False)
        return obstacles


class Simulation:
    """``n`` envs of one configuration, stepped together.

    Args:
        config: The env configuration (validated).
        n: Number of envs.
        max_episode_steps: Truncate episodes after this many steps (None: never; a ``TimeLimit``
            wrapper then does it).
    """

    def __init__(self, config: EnvConfig, n: int = 1, max_episode_steps: int | None = None) -> None:
        c = self.config = config
        self.n = n
        self.max_episode_steps = max_episode_steps
        self.fixed_map = None if c.map in (*FAMILIES, "random") else resolve_map(c.map)
        for family, params in c.map_params.items():
            try:
                map_params(family, params)
            except ValueError as exc:
                raise ConfigError(f"map_params: {exc}") from exc
        self.head_angles = np.array(c.sonar.head_angles)
        self.max_beams = math.ceil(c.control_period / c.sonar.ping_period) + 1
        self.mount = c.vehicle.sonar_mount
        self.observation = make_observation(c, self.max_beams)
        self.detector = make_detector(c.detector, c.sonar.bin_length)
        self._obstacle_sets = _ObstacleCache(c.vehicle.hull_radius)
        self.vehicle = SparusII(c.vehicle, n)
        self.world = World(c.vehicle, n)
        self.nav = DeadReckoning(c.navigation, n)
        self.current = OceanCurrent(c.current, n)
        self.obstacles = ObstacleBatch(n)
        self.sonar = Sonar(c.sonar, n)
        self.head = SonarHead(c.sonar, n)
        self.memory = DetectionMemory(c.memory, n)
        self.image = np.zeros((n, len(self.head_angles), c.sonar.bins), dtype=np.uint8)
        self.maps: list[Map | None] = [None] * n
        self.rngs: list[np.random.Generator | None] = [None] * n
        self.trails: list[list[tuple[float, float]]] = [[] for _ in range(n)]
        self.ticks = np.zeros(n, dtype=np.int64)  # physics steps since the episode start
        self.steps = np.zeros(n, dtype=np.int64)  # agent steps since the episode start
        self.prev_action = np.zeros((n, 2), dtype=np.float32)
        self.goal = np.zeros((n, 3))  # x, y, radius [m]
        self.size = np.zeros((n, 2))  # map width and height [m]
        self.goal_distance = np.zeros(n)
        self.clearance = np.zeros(n)
        self.head_angle = np.zeros(n)  # where each sonar head points next, relative to the bow [rad]
        self.last_pings: Pings | None = None
        self.last_detections = (np.zeros(0, dtype=np.int64), np.zeros((0, 2)))  # env and xy of the last step's
        # Poses during the last step, at each physics tick: true x, y, yaw then estimated x, y, yaw.
        self._poses = np.zeros((n, c.substeps + 1, 6))
        self._status = ["under way"] * n
        self._step_start = np.zeros(n, dtype=np.int64)  # ticks at the start of the last step

    @property
    def time(self) -> np.ndarray:
        """Episode time of each env [s]; counted in physics ticks, so ping times stay exact."""
        return self.ticks * self.config.physics_period

    # -- episode set-up ------------------------------------------------------------------------
    def draw_map(self, options: dict[str, Any], rng: np.random.Generator) -> Map:
        """The map of a new episode: given in ``options``, fixed by the config, or generated."""
        if "map" in options:
            given = options["map"]
            return given if isinstance(given, Map) else resolve_map(given) or self._generate(given, options, rng)
        if self.fixed_map is not None:
            return self.fixed_map
        family = self.config.map
        if family == "random":
            family = FAMILIES[int(rng.integers(len(FAMILIES)))]
        return self._generate(family, options, rng)

    def _generate(self, family: str, options: dict[str, Any], rng: np.random.Generator) -> Map:
        seed = options.get("map_seed")
        if seed is None:
            seed = int(rng.integers(*TRAIN_SEED_RANGE))
        return generate_map(family, int(seed), **self.config.map_params.get(family, {}))

    def reset(self, row: int, rng: np.random.Generator, options: dict[str, Any] | None = None) -> None:
        """Start a new episode in env ``row``, drawing from ``rng`` (kept as that env's generator)."""
        options = dict(options or {})
        unknown = set(options) - set(RESET_OPTIONS)
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; valid: {list(RESET_OPTIONS)}")
        self.rngs[row] = rng
        self.maps[row] = world_map = self.draw_map(options, rng)
        start = (world_map.start.x, world_map.start.y, world_map.start.heading)
        obstacles = self._obstacle_sets(world_map)
        self.obstacles.set(row, obstacles)
        self.world.reset(row, obstacles, start)
        self.sonar.set_altitude(row, world_map.altitude)
        self.vehicle.reset(row)
        self.nav.reset(row, start, rng)
        speed, direction = self._current(world_map, rng)
        self.current.reset(row, speed, direction, rng)
        self.head.reset(row, int(rng.integers(1 << 30)))
        self.memory.reset(row)
        self.image[row] = 0
        self.ticks[row] = self.steps[row] = 0
        self.prev_action[row] = 0.0
        self.goal[row] = world_map.goal.x, world_map.goal.y, world_map.goal.radius
        self.size[row] = world_map.size
        self.trails[row] = [start[:2]]
        self._status[row] = "under way"
        self.goal_distance[row] = math.hypot(world_map.goal.x - start[0], world_map.goal.y - start[1])
        self.head_angle[row] = self.head_angles[self.head.index(0, row)]
        rows = np.array([row])
        self.clearance[row] = self.world.clearance(self.obstacles, CLEARANCE_CAP)[row]
        self._forget_pings(rows)

    def _current(self, world_map: Map, rng: np.random.Generator) -> tuple[float, float]:
        cc = self.config.current
        speed = cc.speed if cc.speed is not None else (world_map.current.speed if world_map.current else 0.1)
        if cc.direction is not None:
            direction = math.radians(cc.direction)
        elif world_map.current is not None:
            direction = world_map.current.direction
        else:
            direction = float(rng.uniform(-math.pi, math.pi))
        return speed, direction

    def _forget_pings(self, rows: np.ndarray) -> None:
        """Drop the last step's pings and detections of envs ``rows`` (they start a new episode)."""
        if self.last_pings is not None:
            keep = ~np.isin(self.last_pings.env, rows)
            p = self.last_pings
            index = np.cumsum(keep) - 1
            det = keep[p.beam]
            self.last_pings = Pings(p.env[keep], p.time[keep], p.head[keep], p.angle[keep], p.pose_true[keep],
                                    p.pose_est[keep], p.intensity[keep], index[p.beam[det]], p.bin[det])
        env, xy = self.last_detections
        keep = ~np.isin(env, rows)
        self.last_detections = env[keep], xy[keep]

    # -- stepping ------------------------------------------------------------------------------
    def step(self, actions: np.ndarray, live: np.ndarray | None = None) -> StepResult:
        """Advance the ``live`` envs (all if None) by one control period under ``actions`` (n, 2), already
        checked and clipped. The others keep their state and draw nothing; their entries of the result
        mean nothing."""
        live = np.ones(self.n, dtype=np.bool_) if live is None else live
        collided, outside = self._simulate(actions, live)
        self._scan(live)
        action_change = self._action_change(actions)
        self.prev_action[live] = actions[live]
        self.clearance = self.world.clearance(self.obstacles, CLEARANCE_CAP)
        distance = np.hypot(self.goal[:, 0] - self.world.x, self.goal[:, 1] - self.world.y)
        success = (distance <= self.goal[:, 2]) & ~collided
        rewards = self._rewards(distance, success, collided | outside, action_change)
        self.goal_distance = distance
        self.steps += live
        terminated = success | collided | outside
        limit = self.max_episode_steps
        truncated = (self.steps >= limit) & ~terminated if limit is not None else np.zeros(self.n, dtype=np.bool_)
        reward = sum(rewards.values())
        for i in np.flatnonzero(terminated):
            self._status[i] = "collision" if collided[i] else "out of bounds" if outside[i] else "goal reached"
        return StepResult(reward, rewards, success, collided.copy(), outside, terminated, truncated)

    def _simulate(self, actions: np.ndarray, live: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Run the controllers and physics for one control period; record the poses for the sonar."""
        c = self.config
        dt, substeps = c.physics_period, c.substeps
        u_ref, r_ref = self.vehicle.setpoints(actions[:, 0], actions[:, 1])
        # Per env, as a lone env draws them: the current's and the DVL's innovations of the step.
        noise = np.zeros((self.n, 2 + 2 * substeps))
        for i in np.flatnonzero(live).tolist():
            noise[i] = self.rngs[i].standard_normal(2 + 2 * substeps)  # type: ignore[union-attr]
        # The current varies over minutes: one Gauss–Markov step per control period is exact enough.
        self.current.advance(c.control_period, noise[:, 0], noise[:, 1], live)
        current = self.current.velocity
        world, nav, vehicle = self.world, self.nav, self.vehicle
        self._step_start = self.ticks.copy()
        active = live.copy()
        outside = np.zeros(self.n, dtype=np.bool_)
        _record(self._poses, 0, active, world.x, world.y, world.yaw, nav.x, nav.y, nav.yaw)
        for i in range(substeps):
            vehicle.step(dt, u_ref, r_ref, nav.u, nav.r, active)
            world.move(dt, vehicle.u, vehicle.v, vehicle.r, current, active)
            nav.update(dt, world.yaw_start, world.yaw, world.vx, world.vy, vehicle.r, noise[:, 2 + 2 * i],
                       noise[:, 3 + 2 * i], active)
            _record(self._poses, i + 1, active, world.x, world.y, world.yaw, nav.x, nav.y, nav.yaw)
            if not _advance(active, self.ticks, outside, world.collided, world.x, world.y, self.size):
                break
        for i in np.flatnonzero(live).tolist():
            self.trails[i].append((float(world.x[i]), float(world.y[i])))
        return world.collided, outside

    def _scan(self, live: np.ndarray) -> None:
        """Fire the pings due in the last control period, detect, and remember."""
        c = self.config
        env, ping_t, head, _ = self.head.take(np.where(live, self.time, -1.0))
        self.head_angle = self.head_angles[self.head.index(self.head.next_ping, np.arange(self.n))]
        if len(env) == 0:
            self.last_pings = None
            self.last_detections = (np.zeros(0, dtype=np.int64), np.zeros((0, 2)))
            return
        poses = _interpolate(ping_t, env, self._step_start * c.physics_period, c.physics_period, self._poses,
                             self.ticks - self._step_start)
        pose_true, pose_est = poses[:, :3], poses[:, 3:]
        angle = self.head_angles[head]
        origins = _sonar_origins(pose_true, self.mount)
        intensity = self.sonar.ping(self.obstacles, env, origins, pose_true[:, 2] + angle, self.rngs)  # type: ignore[arg-type]
        self.image[env, head] = intensity
        beam, bins = self.detector.detect(intensity)
        self.last_pings = Pings(env, ping_t, head, angle, pose_true, pose_est, intensity, beam, bins)
        # Each detection is placed with the estimated pose of its own ping: motion compensation.
        origin = _sonar_origins(pose_est[beam], self.mount)
        bearing = pose_est[beam, 2] + angle[beam]
        ranges = self.sonar.centres[bins]
        xy = origin + ranges[:, None] * np.stack([np.cos(bearing), np.sin(bearing)], axis=1)
        self.memory.add(xy, origin, ping_t[beam], intensity[beam, bins], env[beam])
        self.last_detections = env[beam], xy

    def _action_change(self, actions: np.ndarray) -> np.ndarray:
        """The action-change reward term; nothing to compute when its weight is 0 (the default)."""
        weight = self.config.reward.action_change
        if not weight:
            return np.zeros(self.n)
        return weight * np.sum((actions - self.prev_action) ** 2, axis=1)

    def _rewards(self, distance: np.ndarray, success: np.ndarray, failed: np.ndarray,
                 action_change: np.ndarray) -> dict[str, np.ndarray]:
        r = self.config.reward
        period = self.config.control_period
        near = np.maximum(0.0, 1.0 - self.clearance / r.proximity_distance)
        return {
            "progress": r.progress * (self.goal_distance - distance),
            "success": np.where(success, r.success, 0.0),
            "collision": np.where(failed, r.collision, 0.0),
            "time": np.full(self.n, r.time * period),
            "proximity": r.proximity * near * near * period,
            "action_change": action_change,
        }

    # -- what the vehicles know ------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        """What every vehicle knows now, in its navigation frame."""
        nav = self.nav
        return Snapshot(
            pose_est=np.stack([nav.x, nav.y, nav.yaw], axis=1),
            velocity_est=np.stack([nav.u, nav.v, nav.r], axis=1),
            goal=self.goal,
            head_angle=self.head_angle,
            prev_action=self.prev_action,
            time=self.time,
            image=self.image,
            memory=self.memory,
            pings=self.last_pings,
        )

    def observe(self) -> Any:
        """The observations of all envs, with a leading env axis."""
        return self.observation.observe(self.snapshot())

    def render_state(self, row: int) -> RenderState:
        """What a picture of env ``row`` shows."""
        world_map = self.maps[row]
        if world_map is None:
            raise RuntimeError("call reset() before render()")
        env, xy = self.last_detections
        now = float(self.time[row])
        return RenderState(
            map=world_map,
            pose=self.world.pose(row),
            image=self.image[row],
            trail=self.trails[row],
            pings=self.last_pings.of(row) if self.last_pings is not None and (self.last_pings.env == row).any() else None,
            detections=self.memory.recent(now, row)[0],
            new_detections=xy[env == row],
            time=now,
            goal_distance=float(self.goal_distance[row]),
            clearance=float(self.clearance[row]),
            current_speed=float(self.current.speed[row]),
            current_direction=float(self.current.direction[row]),
            status=self._status[row],
        )


@njit(cache=True)
def _record(poses, tick, active, x, y, yaw, x_est, y_est, yaw_est):  # pragma: no cover - compiled
    """Keep the true and estimated poses of the active envs at physics tick ``tick`` of the step."""
    for i in range(poses.shape[0]):
        if active[i]:
            poses[i, tick, 0], poses[i, tick, 1], poses[i, tick, 2] = x[i], y[i], yaw[i]
            poses[i, tick, 3], poses[i, tick, 4], poses[i, tick, 5] = x_est[i], y_est[i], yaw_est[i]


@njit(cache=True)
def _advance(active, ticks, outside, collided, x, y, size):  # pragma: no cover - compiled
    """Count the tick of the active envs and stop those that left their map or touched an obstacle.

    Returns whether any env is still active.
    """
    any_active = False
    for i in range(active.shape[0]):
        if not active[i]:
            continue
        ticks[i] += 1
        outside[i] = not (0.0 <= x[i] <= size[i, 0] and 0.0 <= y[i] <= size[i, 1])
        active[i] = not (outside[i] or collided[i])
        any_active |= active[i]
    return any_active


def _interpolate(t: np.ndarray, env: np.ndarray, t0: np.ndarray, dt: float, poses: np.ndarray,
                 ticks: np.ndarray) -> np.ndarray:
    """Poses of env ``env[j]`` at time ``t[j]``, linearly interpolated between its ``ticks + 1`` recorded
    poses ``poses[env]``, sampled every ``dt`` from ``t0[env]``.

    Headings are continuous (never wrapped) along an episode, so they interpolate like positions.
    """
    s = (t - t0[env]) * (1.0 / dt)
    last = ticks[env]
    i = np.minimum(s.astype(np.intp), last - 1)
    w = (s - i)[:, None]
    a = poses[env, i]
    return a + w * (poses[env, np.minimum(i + 1, last)] - a)


def _sonar_origins(poses: np.ndarray, mount: float) -> np.ndarray:
    """Positions of the sonar head, ``mount`` metres ahead of the vehicle poses ``(n, 3)``."""
    out = poses[:, :2].copy()
    out[:, 0] += mount * np.cos(poses[:, 2])
    out[:, 1] += mount * np.sin(poses[:, 2])
    return out
