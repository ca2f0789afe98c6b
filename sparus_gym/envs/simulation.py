"""The simulation core: ``n`` SparusMSIS worlds advanced together, one array row per env.

Data flow of one step, each stage one call over the whole batch:
action → velocity controller and thrusters (10 Hz) → pymunk world → sonar pings at their own
times and poses → detector → memory → observation. :class:`~sparus_gym.envs.SparusMSISEnv` is a
batch of one; :class:`~sparus_gym.envs.SparusMSISVectorEnv` a batch of many. Env ``i`` draws its
randomness from its own generator ``rngs[i]`` in the same order as a lone env, so a batch row
follows exactly the trajectory of a single env seeded alike.
"""

from __future__ import annotations

import hashlib
import math
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from sparus_gym.checks import check_keys
from sparus_gym.config import ConfigError, EnvConfig
from sparus_gym.envs.actions import Assist, AssistedObservation
from sparus_gym.envs.observation import Observation, Snapshot, make_observation
from sparus_gym.jit import plain
from sparus_gym.maps import (
    FAMILIES,
    TRAIN_SEED_RANGE,
    TRAINING_FAMILIES,
    Map,
    generate_map,
    map_params,
    resolve_map,
)
from sparus_gym.planning.progress import GoalDistance
from sparus_gym.planning.route import RoutePlanner
from sparus_gym.sim import current, navigation, vehicle, world
from sparus_gym.sim.current import CurrentState, OceanCurrent
from sparus_gym.sim.detector import echo_ends, make_detector
from sparus_gym.sim.memory import DetectionMemory, OccupancyGrid
from sparus_gym.sim.navigation import CurrentEstimator, DeadReckoning, NavState
from sparus_gym.sim.raycast import ObstacleBatch, ObstacleSet
from sparus_gym.sim.sonar import Pings, PingSchedule, Sonar
from sparus_gym.sim.vehicle import SparusII, VehicleParams, VehicleState
from sparus_gym.sim.world import HullState, World

__all__ = ["CLEARANCE_CAP", "RESET_OPTIONS", "REWARD_TERMS", "RenderState", "Simulation", "StepResult"]

#: True clearance is measured up to this distance [m]; farther obstacles read as this value.
CLEARANCE_CAP = 10.0
#: Terms of the reward, in ``info["reward_<term>"]``.
REWARD_TERMS = ("progress", "success", "collision", "out_of_bounds", "time", "proximity", "action_change")
#: What ``RenderState.status`` says of each code of ``Simulation._status``.
_STATUS = ("under way", "goal reached", "collision", "out of bounds")
#: Keys of ``reset(options=...)``.
RESET_OPTIONS = ("map", "map_seed")


@dataclass(slots=True)
class StepResult:
    """What one step of the batch gives, one entry per env."""

    reward: np.ndarray
    terms: np.ndarray  # (n, REWARD_TERMS) each term of the reward
    success: np.ndarray
    collision: np.ndarray
    out_of_bounds: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray

    @property
    def rewards(self) -> dict[str, np.ndarray]:
        """Each reward term by name."""
        return dict(zip(REWARD_TERMS, self.terms.T, strict=True))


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


class _Step(NamedTuple):
    """One step of the batch as :func:`_physics` reads and writes it: constants, then one row per env."""

    dt: float  # physics period [s]
    substeps: int  # physics steps per agent step
    gains: tuple[float, float, float, float]  # the current's over a control period (OceanCurrent.gains)
    normals: np.ndarray  # (n, 2 + 2 substeps) the step's standard normals: the current's, then the DVL's per substep
    locks: np.ndarray  # (n, substeps) uniforms of the DVL's bottom lock per substep (read only with dropouts)
    u_ref: np.ndarray  # surge set-point [m/s]
    r_ref: np.ndarray  # yaw-rate set-point [rad/s]
    cx: np.ndarray  # the current's velocity during the step [m/s]
    cy: np.ndarray
    active: np.ndarray  # bool: still moving (stepped, and neither collided nor out of the area)
    substep: np.ndarray  # physics steps done
    outside: np.ndarray  # bool: left the operating area
    step_start: np.ndarray  # ticks at the start of the step
    poses: np.ndarray  # (n, substeps + 1, 6) true then estimated x, y, yaw at each tick of the step


class _Episodes(NamedTuple):
    """Each env's episode as the kernels read and write it: one row per env."""

    goal: np.ndarray  # (n, 3) x, y, radius [m]
    size: np.ndarray  # (n, 2) map width and height [m]
    ticks: np.ndarray  # physics steps since the episode start
    steps: np.ndarray  # agent steps since the episode start
    prev_action: np.ndarray  # (n, 2) float32
    goal_distance: np.ndarray  # straight to the goal's centre [m]
    progress_left: np.ndarray  # the distance left by the progress reward's metric [m]
    status: np.ndarray  # index into _STATUS


class _Rules(NamedTuple):
    """How :func:`_outcome` scores a step."""

    weights: np.ndarray  # progress, success, collision, out of bounds, time and proximity per step,
    # proximity distance, action change
    limit: int  # truncate at this many steps (-1: never)
    geodesic: bool  # the progress metric is looked up (else the straight distance, which the kernel measures)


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
        self.fixed_map = None if c.map in (*FAMILIES, *TRAINING_FAMILIES, "random") else resolve_map(c.map)
        for family, params in c.map_params.items():
            try:
                map_params(family, params, c.vehicle.hull_radius)
            except ValueError as exc:
                raise ConfigError(f"map_params: {exc}") from exc
        check_keys(c.map_weights, (*FAMILIES, *TRAINING_FAMILIES), where="map_weights", what="family name",
                   error=ConfigError)
        # A training-only family is drawn only where map_weights weighs it, so that without it the families
        # drawn, and their draws, are the benchmark's.
        self._families = (*FAMILIES, *(f for f in TRAINING_FAMILIES if c.map_weights.get(f, 0.0) > 0))
        weights = np.array([float(c.map_weights.get(f, 1.0)) for f in self._families])
        if not weights.sum() > 0:
            raise ConfigError(f"map_weights leave no family to draw: {c.map_weights!r}")
        # Unweighted, a family is one integer draw (the maps' distribution without weights); weighted, a uniform.
        self._family_shares = None if not c.map_weights else weights / weights.sum()
        self.head_positions = np.array(c.sonar.head_positions)  # angles of one sweep's head positions [rad]
        self.max_beams = math.ceil(c.control_period / c.sonar.ping_period) + 1
        self.mount = c.vehicle.sonar_mount
        # The residual action modes' planner, whose command the observation shows and the action corrects.
        self.assist = None if c.action_mode == "direct" else Assist(c, n, self.max_beams)
        base = make_observation(c, self.max_beams)
        needs = base.needs
        self.observation: Observation = base if self.assist is None else AssistedObservation(base, self.assist)
        self.detector = make_detector(c.detector, c.sonar.bin_length)
        self._obstacle_sets = _ObstacleCache(c.vehicle.hull_radius)
        self.vehicle = SparusII(c.vehicle, n)
        self.world = World(c.vehicle, n)
        self.nav = DeadReckoning(c.navigation, n, c.physics_period)
        self.current = OceanCurrent(c.current, n)
        self.obstacles = ObstacleBatch(n)
        self.sonar = Sonar(c.sonar, n)
        self.schedule = PingSchedule(c.sonar, n)
        self.memory = DetectionMemory(c.memory, n)
        # Only an observation type that reads the grid, or plans on it, pays for painting it and planning;
        # likewise for the current's estimate (the DWA makes its own).
        o = c.observation
        self.occupancy = OccupancyGrid(o.grid_resolution, n) if needs.grid else None
        self.route = RoutePlanner(o, o.grid_resolution, n) if needs.route else None
        self.drift = (CurrentEstimator(n, c.control_period, o.drift_time_constant, o.drift_turn_rate)
                      if needs.drift else None)
        self.image = np.zeros((n, len(self.head_positions), c.sonar.bins), dtype=np.uint8)
        self.maps: list[Map | None] = [None] * n
        self.rngs: list[np.random.Generator | None] = [None] * n
        self.trails: list[list[tuple[float, float]]] = [[] for _ in range(n)]
        self._episodes = _Episodes(goal=np.zeros((n, 3)), size=np.zeros((n, 2)), ticks=np.zeros(n, dtype=np.int64),
                                   steps=np.zeros(n, dtype=np.int64), prev_action=np.zeros((n, 2), dtype=np.float32),
                                   goal_distance=np.zeros(n), progress_left=np.zeros(n),
                                   status=np.zeros(n, dtype=np.int64))
        # Each also under its own name (see _Episodes).
        (self.goal, self.size, self.ticks, self.steps, self.prev_action, self.goal_distance, self.progress_left,
         self._status) = self._episodes
        self.progress = GoalDistance(c.reward.progress_metric, c.vehicle.hull_radius, n)
        self.clearance = np.zeros(n)
        self.next_head_angle = np.zeros(n)  # where each head points for its next ping, from the bow [rad]
        self.last_pings: Pings | None = None
        self.last_detections = (np.zeros(0, dtype=np.int64), np.zeros((0, 2)))  # env and xy of the last step's
        self._everyone = np.ones(n, dtype=np.bool_)  # the live mask of a step of all envs (never written)
        # Uniforms each env draws per step: current and DVL innovations, then per ping speckle and noise.
        self._uniforms = np.empty((n, 2 + 2 * c.substeps + self.max_beams * 2 * c.sonar.bins))
        #: The pings' part of each env's draws: a block (speckle, noise) of uniforms per ping.
        self._blocks = self._uniforms[:, 2 + 2 * c.substeps :].reshape(n, self.max_beams, 2, c.sonar.bins)
        # The condition factors' draws (sparus_gym.conditions: the veer's sense, the DVL's lock, spurious
        # echoes) come from a generator of their own per episode, derived from the env's without drawing
        # from it (_condition_stream): a factor left off draws nothing, and a level changes no other draw
        # of the episode. Each is drawn whenever any is on, so one factor's draws never depend on another's.
        self._conditions = (c.current.veer_rate > 0 or c.navigation.dropout_fraction > 0
                            or c.sonar.spurious_rate > 0)
        self.condition_rngs: list[np.random.Generator | None] = [None] * n
        # Per step: the DVL's lock per substep, and whether and where each ping returns a spurious echo;
        # arrays of their own, not views of one, so that the kernels see one memory layout whatever n.
        self._locks = np.zeros((n, c.substeps))
        self._spurious = np.zeros((n, self.max_beams, 2))
        # What _physics reads and writes besides the components, kept to spare allocations.
        self._step = _Step(dt=c.physics_period, substeps=c.substeps, gains=self.current.gains(c.control_period),
                           normals=np.empty((n, 2 + 2 * c.substeps)),
                           locks=self._locks, u_ref=np.empty(n), r_ref=np.empty(n),
                           cx=np.empty(n), cy=np.empty(n), active=np.zeros(n, dtype=np.bool_),
                           substep=np.zeros(n, dtype=np.int64), outside=np.zeros(n, dtype=np.bool_),
                           step_start=np.zeros(n, dtype=np.int64), poses=np.zeros((n, c.substeps + 1, 6)))
        self._step_start = self._step.step_start  # ticks at the start of the last step
        # Poses during the last step, at each physics tick: true x, y, yaw then estimated x, y, yaw.
        self._poses = self._step.poses
        r = c.reward  # the weights _outcome reads, in its order
        self._weights = np.array([r.progress, r.success, r.collision, r.out_of_bounds, r.time * c.control_period,
                                  r.proximity * c.control_period, r.proximity_distance, r.action_change])

    @property
    def time(self) -> np.ndarray:
        """Episode time of each env [s]; counted in physics ticks, so ping times stay exact."""
        return self.ticks * self.config.physics_period

    # -- episode set-up ------------------------------------------------------------------------
    def episode_map(self, options: dict[str, Any], rng: np.random.Generator) -> Map:
        """The map of a new episode: given in ``options``, fixed by the config, or generated."""
        if "map" in options:
            given = options["map"]
            return given if isinstance(given, Map) else resolve_map(given) or self._generate(given, options, rng)
        if self.fixed_map is not None:
            return self.fixed_map
        return self._generate(self.episode_family(rng), options, rng)

    def episode_family(self, rng: np.random.Generator) -> str:
        """The family of a new generated map: the config's, or under ``map="random"`` one drawn from ``rng``
        (uniformly among the benchmark's families, or by ``map_weights``, which may add training-only ones)."""
        if self.config.map != "random":
            return self.config.map
        if self._family_shares is None:
            return self._families[int(rng.integers(len(self._families)))]
        return self._families[int(rng.choice(len(self._families), p=self._family_shares))]

    def _generate(self, family: str, options: dict[str, Any], rng: np.random.Generator) -> Map:
        seed = options.get("map_seed")
        if seed is None:
            seed = int(rng.integers(*TRAIN_SEED_RANGE))
        c = self.config
        return generate_map(family, int(seed), hull_radius=c.vehicle.hull_radius, **c.map_params.get(family, {}))

    def reset(self, row: int, rng: np.random.Generator, options: dict[str, Any] | None = None) -> None:
        """Start a new episode in env ``row``, drawing from ``rng`` (kept as that env's generator)."""
        options = dict(options or {})
        check_keys(options, RESET_OPTIONS, what="reset option")
        self.rngs[row] = rng
        veer, lock = 1.0, 1.0  # counter-clockwise, with lock: what the draws below give with the factors off
        if self._conditions:
            self.condition_rngs[row] = conditions = _condition_stream(rng)
            veer, lock = conditions.random(2)
        self.maps[row] = world_map = self.episode_map(options, rng)
        start = (world_map.start.x, world_map.start.y, world_map.start.heading)
        obstacles = self._obstacle_sets(world_map)
        self.obstacles.set(row, obstacles)
        self.world.reset(row, obstacles, start)
        self.sonar.set_altitude(row, world_map.altitude)
        self.vehicle.reset(row)
        self.nav.reset(row, start, rng, lock=bool(lock >= self.config.navigation.dropout_fraction))
        speed, direction = self._current(world_map, rng)
        self.current.reset(row, speed, direction, rng, clockwise=bool(veer < 0.5))
        self.schedule.reset(row, int(rng.integers(1 << 30)))
        self.memory.reset(row)
        if self.occupancy is not None:
            self.occupancy.reset(row, world_map.size)
        if self.drift is not None:  # the reading at the fix, as a policy reading the first observation takes it
            self.drift.reset(row)
            self.drift.update(self.nav.yaw, self.nav.v, self.nav.r, (np.arange(self.n) == row) & self.nav.lock)
        self.image[row] = 0
        self.ticks[row] = self.steps[row] = 0
        self.prev_action[row] = 0.0
        self.goal[row] = world_map.goal.x, world_map.goal.y, world_map.goal.radius
        if self.route is not None:
            assert self.occupancy is not None
            self.route.reset(row, self.occupancy, self.goal)
        self.size[row] = world_map.size
        self.trails[row] = [start[:2]]
        self._status[row] = 0
        self.goal_distance[row] = math.hypot(world_map.goal.x - start[0], world_map.goal.y - start[1])
        self.progress_left[row] = self.goal_distance[row]
        if self.progress.geodesic:
            self.progress.reset(row, world_map)
            self.progress_left[row] = self.progress.measure(self.world.x, self.world.y, self.progress_left)[row]
        self.next_head_angle[row] = self.head_positions[self.schedule.next_position[row]]
        self.clearance[row] = self.world.clearance(self.obstacles, CLEARANCE_CAP, row)[row]
        self._forget_pings(np.array([row]))
        if self.assist is not None:
            self.assist.restart(row)

    def _current(self, world_map: Map, rng: np.random.Generator) -> tuple[float, float]:
        cc = self.config.current
        speed = cc.speed if cc.speed is not None else (world_map.current.speed if world_map.current else 0.1)
        speed += cc.extra_speed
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
            self.last_pings = Pings(p.env[keep], p.time[keep], p.position[keep], p.angle[keep], p.pose_true[keep],
                                    p.pose_est[keep], p.intensity[keep], index[p.beam[det]], p.bin[det],
                                    p.echo_end[keep])
        env, xy = self.last_detections
        keep = ~np.isin(env, rows)
        self.last_detections = env[keep], xy[keep]

    # -- stepping ------------------------------------------------------------------------------
    def step(self, actions: np.ndarray, live: np.ndarray | None = None) -> StepResult:
        """Advance the ``live`` envs (all if None) by one control period under ``actions`` (n, 2), already
        checked and clipped. The others keep their state and draw nothing; their entries of the result
        mean nothing."""
        live = self._everyone if live is None else live
        if self.assist is not None:  # the action corrects the planner's command for the state stepped from
            actions = np.clip(self.assist.commands(self.snapshot()) + actions, -1.0, 1.0)
            self.assist.advance(live)
        uniforms = self._random_numbers(live)
        _, outside = self._simulate(actions, live, uniforms)
        if self.drift is not None:  # a DVL without lock gives no reading of the current
            self.drift.update(self.nav.yaw, self.nav.v, self.nav.r, live & self.nav.lock)
        self._scan(live)
        if self.route is not None:
            assert self.occupancy is not None
            self.route.update(self.occupancy, self.goal, self.time, live)
        self.clearance = self.world.clearance(self.obstacles, CLEARANCE_CAP)
        terms = np.empty((self.n, len(REWARD_TERMS) + 1))  # the terms, then their sum
        outcome = np.empty((self.n, 5), dtype=np.bool_)
        # Straight, the kernel measures the distance itself; geodesic, it is looked up first.
        geodesic, left = self.progress.geodesic, self.progress_left
        to_go = self.progress.measure(self.world.x, self.world.y, left) if geodesic else left
        limit = -1 if self.max_episode_steps is None else self.max_episode_steps
        _outcome(actions, live, plain(self._episodes), plain(self.world.state), outside, self.clearance, to_go,
                 (self._weights, limit, geodesic), terms, outcome)
        success, terminated, truncated = outcome[:, 0], outcome[:, 3], outcome[:, 4]
        return StepResult(terms[:, -1], terms[:, :-1], success, outcome[:, 1], outcome[:, 2], terminated, truncated)

    def _random_numbers(self, live: np.ndarray) -> np.ndarray:
        """Every random number of a step, per live env in one call of its own generator (as a lone env
        draws them): the current's and the DVL's innovations, then the speckle and the noise of the
        pings that fit in a step, unused ones left over; and with a condition factor on, its draws
        from the env's condition generator."""
        uniforms = self._uniforms
        for i, on in enumerate(live.tolist()):
            if on:
                self.rngs[i].random(out=uniforms[i])  # type: ignore[union-attr]
                if self._conditions:
                    conditions = self.condition_rngs[i]
                    conditions.random(out=self._locks[i])  # type: ignore[union-attr]
                    conditions.random(out=self._spurious[i])  # type: ignore[union-attr]
        return uniforms

    def _simulate(self, actions: np.ndarray, live: np.ndarray, uniforms: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Run the controllers and physics for one control period; record the poses for the sonar."""
        world, vehicle, step = self.world, self.vehicle, self._step
        step.substep[:] = 0
        step.active[:] = live
        step.outside[:] = False
        # Far from obstacles every substep of every env runs in one call; an env whose hull may touch
        # something stops there until pymunk has stepped it, then the call resumes where it stopped.
        while _physics(actions, uniforms, plain(step), plain(self._episodes), plain(vehicle.params),
                       plain(vehicle.state), plain(self.current.state), world.reach, plain(world.state),
                       plain(self.nav.state)):
            world.step_near(step.dt, vehicle.r)
        for i, on, x, y in zip(range(self.n), live.tolist(), world.x.tolist(), world.y.tolist(), strict=True):
            if on:
                self.trails[i].append((x, y))
        return world.collided, step.outside.copy()

    def _scan(self, live: np.ndarray) -> None:
        """Fire the pings due in the last control period, detect, and remember."""
        c = self.config
        env, ping_t, position, slot = self.schedule.take(np.where(live, self.time, -1.0))
        self.next_head_angle = self.head_positions[self.schedule.next_position]
        if len(env) == 0:
            self.last_pings = None
            self.last_detections = (np.zeros(0, dtype=np.int64), np.zeros((0, 2)))
            return
        poses, origins, angle, bearing = _ping_poses(ping_t, env, position, self.head_positions, self._step_start,
                                                     self.ticks, c.physics_period, self._poses, self.mount)
        pose_true, pose_est = poses
        # Ping k of an env this step takes the k-th block of its draws.
        intensity = self.sonar.ping(self.obstacles, env, origins, bearing, self._blocks, slot,
                                    self._spurious if self._conditions else None)
        self.image[env, position] = intensity
        beam, bins = self.detector.detect(intensity)
        self.last_pings = Pings(env, ping_t, position, angle, pose_true, pose_est, intensity, beam, bins,
                                echo_ends(intensity, c.detector))
        # Each detection is placed with the estimated pose of its own ping: motion compensation.
        xy = self.memory.add_detections(self.last_pings, self.sonar.centres, self.mount)
        if self.occupancy is not None:
            self.occupancy.add_pings(self.last_pings, self.sonar.centres, c.sonar.range, self.mount, xy)
        self.last_detections = env[beam], xy

    # -- what the vehicles know ------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        """What every vehicle knows now, in its navigation frame."""
        nav = self.nav
        return Snapshot(
            pose_est=nav.estimate,
            velocity_est=nav.velocity,
            goal=self.goal,
            area=self.size,
            head_angle=self.next_head_angle,
            prev_action=self.prev_action,
            time=self.time,
            image=self.image,
            memory=self.memory,
            pings=self.last_pings,
            occupancy=self.occupancy,
            current_est=None if self.drift is None else self.drift.current,
            route=self.route,
            dvl_lock=nav.lock,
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
        pings = self.last_pings
        now = float(self.time[row])
        return RenderState(
            map=world_map,
            pose=self.world.pose(row),
            image=self.image[row],
            trail=self.trails[row],
            pings=pings.of(row) if pings is not None and (pings.env == row).any() else None,
            detections=self.memory.recent(now, row)[0],
            new_detections=xy[env == row],
            time=now,
            goal_distance=float(self.goal_distance[row]),
            clearance=float(self.clearance[row]),
            current_speed=float(self.current.speed[row]),
            current_direction=float(self.current.direction[row]),
            status=_STATUS[self._status[row]],
        )


def _condition_stream(rng: np.random.Generator) -> np.random.Generator:
    """A generator for an episode's condition draws, seeded by the state of ``rng``, which it leaves as it is."""
    digest = hashlib.sha256(b"sparus_gym.conditions")
    digest.update(_state_bytes(rng.bit_generator.state))
    return np.random.default_rng(int.from_bytes(digest.digest()[:16], "little"))


def _state_bytes(value: Any) -> bytes:
    """A bit generator's state (nested dicts of names, integers and arrays) as bytes, in full."""
    if isinstance(value, dict):
        return b"".join(str(k).encode() + b"=" + _state_bytes(v) + b";" for k, v in sorted(value.items()))
    if isinstance(value, np.ndarray):
        return value.tobytes()
    return repr(value).encode()


@njit(cache=True)
def _box_muller(u, out):  # pragma: no cover - compiled
    """Standard normals from pairs of uniforms in [0, 1), exactly (Box–Muller)."""
    for k in range(0, u.shape[0] - 1, 2):
        radius = math.sqrt(-2.0 * math.log1p(-u[k]))
        out[k], out[k + 1] = radius * math.cos(2 * math.pi * u[k + 1]), radius * math.sin(2 * math.pi * u[k + 1])


@njit(cache=True)
def _physics(actions, uniforms, run, episodes, p, vehicle_state, flow, reach, hull, nav):  # pragma: no cover - compiled
    """The step of the active envs: set-points, current, then each substep's controller and vehicle,
    hull motion and dead reckoning.

    The state comes in bundles, each a plain tuple (:mod:`sparus_gym.jit`): ``run`` (:class:`_Step`),
    ``episodes`` (:class:`_Episodes`), the vehicles' ``p`` (``VehicleParams``) and ``vehicle_state``
    (``VehicleState``), the current's ``flow`` (``CurrentState``), the hulls' ``hull`` (``HullState``, with
    ``reach`` their farthest point from the centre [m]) and the navigators' ``nav`` (``NavState``).

    An env whose hull must be stepped in pymunk stops before its dead reckoning, marked ``near``;
    the next call, after pymunk, resumes it there. Returns how many envs are waiting for pymunk.
    """
    run, episodes, p, vehicle_state = _Step(*run), _Episodes(*episodes), VehicleParams(*p), VehicleState(*vehicle_state)
    flow, hull, nav = CurrentState(*flow), HullState(*hull), NavState(*nav)
    dt, normals, u_ref, r_ref, cx, cy = run.dt, run.normals, run.u_ref, run.r_ref, run.cx, run.cy
    active, substep, outside, step_start, poses = run.active, run.substep, run.outside, run.step_start, run.poses
    ticks, size = episodes.ticks, episodes.size
    u, v, r = vehicle_state.u, vehicle_state.v, vehicle_state.r
    x, y, yaw, vx, vy, yaw_start = hull.x, hull.y, hull.yaw, hull.vx, hull.vy, hull.yaw_start
    near, collided, steps = hull.near, hull.collided, hull.steps
    waiting = 0
    for i in range(u.shape[0]):
        if substep[i] == 0 and active[i] and not near[i]:  # the env's step begins
            _box_muller(uniforms[i, : normals.shape[1]], normals[i])
            u_ref[i], r_ref[i] = vehicle.setpoint_one(actions[i, 0], actions[i, 1], p.max_surge, p.max_reverse,
                                                      p.max_yaw_rate)
            # The current varies over minutes: one Gauss–Markov step per control period is exact enough.
            cx[i], cy[i] = current.advance_one(i, run.gains, normals[i, 0], normals[i, 1], flow)
            step_start[i] = ticks[i]
            _keep_pose(poses, i, 0, hull, nav)
        while active[i] and substep[i] < run.substeps:
            if not near[i]:  # near: pymunk has just moved the hull
                vehicle.step_one(i, dt, u_ref[i], r_ref[i], nav.u[i], nav.r[i], p, vehicle_state)
                if world.move_one(i, dt, u[i], v[i], r[i], cx[i], cy[i], reach, hull):
                    near[i] = True
                    waiting += 1
                    steps[0] += 1
                    break
                steps[1] += 1
            near[i] = False
            k = substep[i]
            if nav.lose > 0.0:  # bottom-lock dropouts
                navigation.lock_one(i, run.locks[i, k], nav)
            navigation.update_one(i, dt, yaw_start[i], yaw[i], vx[i], vy[i], r[i], normals[i, 2 + 2 * k],
                                  normals[i, 3 + 2 * k], nav)
            ticks[i] += 1
            substep[i] += 1
            _keep_pose(poses, i, substep[i], hull, nav)
            outside[i] = not (0.0 <= x[i] <= size[i, 0] and 0.0 <= y[i] <= size[i, 1])
            active[i] = not (outside[i] or collided[i])
    return waiting


@njit(cache=True)
def _keep_pose(poses, i, tick, hull, nav):  # pragma: no cover - compiled
    """Keep env ``i``'s true (``hull``) and estimated (``nav``) poses at physics tick ``tick`` of the step."""
    poses[i, tick, 0], poses[i, tick, 1], poses[i, tick, 2] = hull.x[i], hull.y[i], hull.yaw[i]
    poses[i, tick, 3], poses[i, tick, 4], poses[i, tick, 5] = nav.x[i], nav.y[i], nav.yaw[i]


@njit(cache=True)
def _ping_poses(t, env, position, head_positions, start_tick, end_tick, dt, poses,
                mount):  # pragma: no cover - compiled
    """Each ping's true and estimated pose, linearly interpolated between the poses its env kept at
    the ticks of the step; where its sonar head was (``mount`` ahead of the true pose); its head angle
    relative to the bow and its world bearing.

    Headings are continuous (never wrapped) along an episode, so they interpolate like x and y. The
    poses come as ``(2, P, 3)``, true then estimated: each half contiguous whatever ``P``, so the
    kernels they go to see one layout (columns of a ``(P, 6)`` array are contiguous only at ``P = 1``,
    and a step with a single ping compiled them again mid-run).
    """
    out, origins = np.empty((2, t.shape[0], 3)), np.empty((t.shape[0], 2))
    angle, bearing = np.empty(t.shape[0]), np.empty(t.shape[0])
    for j in range(t.shape[0]):
        e = env[j]
        s = (t[j] - start_tick[e] * dt) * (1.0 / dt)
        last = end_tick[e] - start_tick[e]
        i = min(int(s), last - 1)
        w = s - i
        for k in range(6):
            out[k // 3, j, k % 3] = poses[e, i, k] + w * (poses[e, min(i + 1, last), k] - poses[e, i, k])
        origins[j, 0] = out[0, j, 0] + mount * math.cos(out[0, j, 2])
        origins[j, 1] = out[0, j, 1] + mount * math.sin(out[0, j, 2])
        angle[j] = head_positions[position[j]]
        bearing[j] = out[0, j, 2] + angle[j]
    return out, origins, angle, bearing


@njit(cache=True)
def _outcome(actions, live, episodes, hull, outside, clearance, to_go, rules, terms, outcome):  # pragma: no cover
    """Rewards and episode ends of the live envs (see the env card), by the :class:`_Rules` ``rules``; the
    bundles ``episodes``, ``hull`` and ``rules`` come as plain tuples. ``episodes.progress_left`` is the
    distance left by the progress metric, the straight one unless ``rules.geodesic`` (then ``to_go``
    holds the new one). ``rules.weights`` are the reward weights: progress, success, collision, out of
    bounds, time and proximity per step, proximity distance, action change. The last column of
    ``terms`` is the reward, their sum in order (as numpy sums a row of seven).

    ``outcome`` columns: success, collision, out of bounds, terminated, truncated.
    """
    episodes, hull, rules = _Episodes(*episodes), HullState(*hull), _Rules(*rules)
    x, y, collided = hull.x, hull.y, hull.collided
    goal, goal_distance, progress_left, prev_action = (episodes.goal, episodes.goal_distance, episodes.progress_left,
                                                       episodes.prev_action)
    steps, status = episodes.steps, episodes.status
    w, limit, geodesic = rules.weights, rules.limit, rules.geodesic
    for i in range(x.shape[0]):
        if not live[i]:
            terms[i, :] = 0.0
            outcome[i, :] = False
            continue
        distance = math.hypot(goal[i, 0] - x[i], goal[i, 1] - y[i])
        success = distance <= goal[i, 2] and not collided[i]
        near = max(0.0, 1.0 - clearance[i] / w[6])
        change = 0.0
        if w[7] != 0.0:  # the action-change term, off by default
            change = w[7] * ((actions[i, 0] - prev_action[i, 0]) ** 2 + (actions[i, 1] - prev_action[i, 1]) ** 2)
        left = to_go[i] if geodesic else distance
        terms[i, 0] = w[0] * (progress_left[i] - left)
        terms[i, 1] = w[1] if success else 0.0
        terms[i, 2] = w[2] if collided[i] else 0.0
        # A hull that touches an obstacle as it leaves the area has collided (as status says): one of
        # the two failure terms is paid, never both.
        terms[i, 3] = w[3] if outside[i] and not collided[i] else 0.0
        terms[i, 4] = w[4]
        terms[i, 5] = w[5] * near * near
        terms[i, 6] = change
        terms[i, 7] = 0.0
        for k in range(7):
            terms[i, 7] += terms[i, k]
        goal_distance[i] = distance
        progress_left[i] = left
        prev_action[i, 0], prev_action[i, 1] = actions[i, 0], actions[i, 1]
        steps[i] += 1
        terminated = success or collided[i] or outside[i]
        outcome[i, 0], outcome[i, 1], outcome[i, 2] = success, collided[i], outside[i]
        outcome[i, 3] = terminated
        outcome[i, 4] = limit >= 0 and steps[i] >= limit and not terminated
        if terminated:
            status[i] = 1 if success else 2 if collided[i] else 3
