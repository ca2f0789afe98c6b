"""``SparusMSIS-v0``: sonar-based obstacle avoidance by a Sparus II AUV with a Miniking MSIS."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from ..config import ConfigError, EnvConfig, make_config
from ..current import OceanCurrent
from ..detector import make_detector
from ..geometry import ObstacleSet
from ..maps import FAMILIES, TRAIN_SEED_RANGE, Map, generate_map, map_params, resolve_map
from ..memory import DetectionMemory
from ..navigation import DeadReckoning
from ..observation import Snapshot, make_observation
from ..sonar import Pings, Sonar, SonarHead
from ..vehicle import SparusII
from ..world import World

__all__ = ["CLEARANCE_CAP", "SparusMSISEnv"]

#: True clearance is measured up to this distance [m]; farther obstacles read as this value.
CLEARANCE_CAP = 10.0


class SparusMSISEnv(gym.Env, EzPickle):
    """
    ## Description

    A Sparus II AUV crosses a field of rocks or a breakwater of columns at a fixed altitude above a
    flat seabed, to a goal, seeing only through a mechanically scanned imaging sonar (a Tritech
    Miniking: 50 m range, 3° × 40° beam, 1.8° steps, a ±59.4° sector swept back and forth). The
    sonar pings at the rate sound allows (73.6 ms a ping at 50 m), so one sweep takes about 4.9 s and
    the vehicle moves while it scans. An obstacle detector turns each beam into detections, kept for
    a while in the dead-reckoned frame. This rebuilds the system of a 2018 UPV master's thesis
    (ROS/UWSim/COLA2 with move_base's DWA) as a standalone pymunk world.

    Data flow of one step: action → velocity controller and thrusters (10 Hz) → pymunk world → sonar
    pings at their own times and poses → detector → memory → observation.

    ## Action Space

    `Box(-1, 1, (2,), float32)`: a body-velocity request as COLA2 takes it (the thesis's twist2bvr
    node). `action[0]` is the surge set-point: +1 → 1.0 m/s ahead, -1 → 0.2 m/s astern (linear in
    between); `action[1]` the yaw-rate set-point: ±1 → ±0.5 rad/s (positive turns counter-clockwise).
    Out-of-range actions are clipped; a NaN or infinite action raises `ValueError`. The vehicle's
    thrusters (30 N ahead, 12.6 N astern, 0.8 s lag) limit how fast it follows: at full surge little
    yaw authority is left.

    ## Observation Space

    Selected by `obs_mode`; every field comes from the navigation estimate and the sonar, never the
    true map. The navigation vector `nav` (10 values in [-1, 1]) is: estimated goal distance / 100 m
    (clipped), sin and cos of the goal bearing relative to the estimated heading, DVL surge and
    sway / 1 m/s, gyro yaw rate / 0.5 rad/s, sin and cos of the sonar head angle, previous action.

    - `sectors` (default): `Box(-1, 1, (24 + 10,), float32)`, the nearest remembered detection in
      each of 24 bearing sectors (15° each, sector 0 dead ahead, counter-clockwise) divided by the
      sonar range (1 = nothing), then `nav`. For `MlpPolicy`.
    - `image`: `Dict(image=Box(0, 255, (1, 67, 100), uint8), nav=...)`: the latest beam at each
      head position (polar: head positions × range bins). For `MultiInputPolicy`.
    - `dict`: `sectors`, `nav`, `image`, plus `detections` (128 × [x, y, age, intensity], body
      frame, nearest first, zero padded) with `detections_count`, `beams` (the pings of the last step
      as [sonar x, y, world bearing, free range, valid] in the navigation frame, for ray-clearing
      costmaps), `pose` (estimated x, y, yaw) and `goal` (x, y, radius).

    ## Rewards

    Per step, each term also reported in `info["rewards"]`: `progress` +1 per metre of true
    distance gained towards the goal; `success` +50 on arrival; `collision` -50 on touching a
    collidable obstacle or leaving the map; `time` -0.1 per second; `proximity`
    -(1 - clearance / 3 m)² per second while the true clearance is under 3 m; `action_change`
    `reward.action_change` (default 0) times |a_t - a_(t-1)|², a smoothness term for training.

    ## Starting State

    The vehicle starts at rest at the map's start pose. Each episode draws from `np_random`: the map
    (unless fixed by `map=`), the current direction when neither config nor map sets it, the
    navigation drift, the sonar head's starting position, the current variation and the speckle.

    ## Episode End

    Terminated on reaching the goal circle (`info["is_success"]`), on touching a collidable obstacle
    (`info["collision"]`) or on leaving the map's bounds (`info["out_of_bounds"]`, a failure like a
    collision: the world has no walls). Truncated by the `TimeLimit` set at registration (1200 steps
    = 600 s; a 105 m route at 0.3 m/s fits).

    ## Arguments

    `gym.make("SparusMSIS-v0", render_mode=None, config=None, **overrides)`: `config` is a mapping
    (or an `EnvConfig`) and keyword overrides are applied on top, nested as dictionaries, e.g.
    `gym.make("SparusMSIS-v0", map="columns", obs_mode="image", sonar={"intensity_model": "thesis"},
    current={"speed": 0.5})`. Unknown keys raise an error naming them. `map` is `"random"` (rocks or
    columns each episode), `"rocks"`, `"columns"`, a shipped map name (`stone-field`, `breakwater`) or
    a YAML map path. `reset(options={"map_seed": s})` fixes the generated map (the evaluation suites
    use seeds from 2e9 upwards; training draws below 1e9). See `sparus_gym.config` for every field.

    `info` carries `is_success`, `collision`, `out_of_bounds`, `distance_to_goal` (true),
    `clearance` (true distance from the hull to the nearest collidable obstacle, capped at 10 m),
    `cost` (1 when the clearance is under the 1 m safety distance), `rewards`, `pose`, `pose_est`,
    `time` and `map_name`.

    ## Version History

    - v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self, render_mode: str | None = None, config: EnvConfig | dict[str, Any] | None = None, **overrides: Any
    ) -> None:
        EzPickle.__init__(self, render_mode, config, **overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self.config = make_config(config, **overrides)
        c = self.config
        self.fixed_map = None if c.map in (*FAMILIES, "random") else resolve_map(c.map)
        for family, params in c.map_params.items():
            try:
                map_params(family, params)
            except ValueError as exc:
                raise ConfigError(f"map_params: {exc}") from exc
        self.head_angles = np.array(c.sonar.head_angles)
        self.max_beams = math.ceil(c.control_period / c.sonar.ping_period) + 1
        self.mount = c.vehicle.sonar_mount
        self.observation_type = make_observation(c, self.max_beams)
        self.observation_space = self.observation_type.space()
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.detector = make_detector(c.detector, c.sonar.bin_length)
        self.renderer: Any = None
        self.map: Map | None = None

    # -- episode set-up ------------------------------------------------------------------------
    def _draw_map(self, options: dict[str, Any]) -> Map:
        if "map" in options:
            given = options["map"]
            return given if isinstance(given, Map) else resolve_map(given) or self._generate(given, options)
        if self.fixed_map is not None:
            return self.fixed_map
        family = self.config.map
        if family == "random":
            family = FAMILIES[int(self.np_random.integers(len(FAMILIES)))]
        return self._generate(family, options)

    def _generate(self, family: str, options: dict[str, Any]) -> Map:
        seed = options.get("map_seed")
        if seed is None:
            seed = int(self.np_random.integers(*TRAIN_SEED_RANGE))
        params = self.config.map_params.get(family, {})
        return generate_map(family, int(seed), **params)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        c = self.config
        options = dict(options or {})
        unknown = set(options) - {"map", "map_seed"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; valid: ['map', 'map_seed']")
        self.map = world_map = self._draw_map(options)
        rng = self.np_random
        start = (world_map.start.x, world_map.start.y, world_map.start.heading)
        self.world = World(world_map, c.vehicle, start)
        self.vehicle = SparusII(c.vehicle)
        self.nav = DeadReckoning(c.navigation, start, rng)
        self.current = self._make_current(world_map, rng)
        self.obstacles = ObstacleSet(world_map)
        self.sonar = Sonar(c.sonar, self.obstacles, world_map.altitude)
        self.head = SonarHead(c.sonar, int(rng.integers(1 << 30)), self.max_beams)
        self.memory = DetectionMemory(c.memory)
        self.image = np.zeros((len(self.head_angles), c.sonar.bins), dtype=np.uint8)
        self.time = 0.0
        self.ticks = 0
        self.prev_action = np.zeros(2, dtype=np.float32)
        self.last_pings: Pings | None = None
        self.last_detections = _NO_POINTS
        self.trail = [start[:2]]
        self.goal_distance = self._goal_distance()
        self.head_angle = float(self.head_angles[self.head.index(0)])
        self.clearance = self.world.clearance(CLEARANCE_CAP)
        obs = self.observation_type.observe(self._snapshot())
        info = self._info(False, False, False, {})
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _make_current(self, world_map: Map, rng: np.random.Generator) -> OceanCurrent:
        cc = self.config.current
        speed = cc.speed if cc.speed is not None else (world_map.current.speed if world_map.current else 0.1)
        if cc.direction is not None:
            direction = math.radians(cc.direction)
        elif world_map.current is not None:
            direction = world_map.current.direction
        else:
            direction = float(rng.uniform(-math.pi, math.pi))
        return OceanCurrent(cc, speed, direction, rng)

    # -- stepping ------------------------------------------------------------------------------
    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        if self.map is None:
            raise RuntimeError("call reset() before step()")
        act = np.asarray(action, dtype=np.float64)
        if act.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {act.shape}")
        if not np.all(np.isfinite(act)):
            raise ValueError(f"action contains NaN or infinity: {act.tolist()}")
        act = np.clip(act, -1.0, 1.0)
        collided, outside = self._simulate(act)
        self._scan()
        action_change = self._action_change(act)
        self.prev_action = act.astype(np.float32)
        self.clearance = self.world.clearance(CLEARANCE_CAP)
        distance = self._goal_distance()
        success = distance <= self.map.goal.radius and not collided
        rewards = self._rewards(distance, success, collided or outside, action_change)
        self.goal_distance = distance
        terminated = success or collided or outside
        obs = self.observation_type.observe(self._snapshot())
        info = self._info(success, collided, outside, rewards)
        if self.render_mode == "human":
            self.render()
        return obs, float(sum(rewards.values())), terminated, False, info

    def _simulate(self, act: np.ndarray) -> tuple[bool, bool]:
        """Run the controller and physics for one control period; record poses for the sonar."""
        c = self.config
        dt = c.physics_period
        u_ref, r_ref = self.vehicle.setpoints(float(act[0]), float(act[1]))
        width, height = self.map.size  # type: ignore[union-attr]
        t0 = self.time
        x, y, yaw = self.world.pose
        poses = [(x, y, yaw, *self.nav.pose)]
        outside = False
        # The current varies over minutes: one Gauss–Markov step per control period is exact enough.
        noise = self.np_random.standard_normal(2 + 2 * c.substeps).tolist()
        self.current.advance(c.control_period, noise[0], noise[1])
        cx, cy = self.current.velocity
        for i in range(c.substeps):
            v = self.vehicle
            v.step(dt, u_ref, r_ref, self.nav.u, self.nav.r)
            cos, sin = math.cos(yaw), math.sin(yaw)
            vx, vy = cos * v.u - sin * v.v + cx, sin * v.u + cos * v.v + cy
            self.world.step(dt, vx, vy, v.r)
            yaw_start = yaw
            x, y, yaw = self.world.pose
            # The DVL sees the velocity over ground: relative to the water plus the current.
            u_g, v_g = cos * vx + sin * vy, cos * vy - sin * vx
            self.nav.update(dt, yaw_start, yaw, u_g, v_g, v.r, noise[2 + 2 * i], noise[3 + 2 * i])
            self.ticks += 1
            poses.append((x, y, yaw, self.nav.x, self.nav.y, self.nav.yaw))
            outside = not (0.0 <= x <= width and 0.0 <= y <= height)
            if self.world.collided or outside:
                break
        # Time counts physics ticks, so ping times stay exact however long the episode.
        self.time = self.ticks * dt
        self.trail.append((x, y))
        self._history = (t0, dt, np.array(poses))
        return self.world.collided, outside

    def _scan(self) -> None:
        """Fire the pings due in the last control period, detect, and remember."""
        ping_t, head = self.head.take(self.time)
        self.head_angle = float(self.head_angles[self.head.index(self.head.next_ping)])
        self.last_detections = _NO_POINTS
        if len(ping_t) == 0:
            self.last_pings = None
            return
        poses = _interpolate(ping_t, *self._history)
        pose_true, pose_est = poses[:, :3], poses[:, 3:]
        angle = self.head_angles[head]
        intensity = self.sonar.ping(_sonar_origins(pose_true, self.mount), pose_true[:, 2] + angle, self.np_random)
        self.image[head] = intensity
        beam, bins = self.detector.detect(intensity)
        self.last_pings = Pings(ping_t, head, angle, pose_true, pose_est, intensity, beam, bins)
        if len(beam):
            # Each detection is placed with the estimated pose of its own ping: motion compensation.
            origin = _sonar_origins(pose_est[beam], self.mount)
            bearing = pose_est[beam, 2] + angle[beam]
            ranges = self.sonar.centres[bins]
            xy = origin + ranges[:, None] * np.stack([np.cos(bearing), np.sin(bearing)], axis=1)
            self.memory.add(xy, origin, ping_t[beam], intensity[beam, bins])
            self.last_detections = xy

    def _goal_distance(self) -> float:
        x, y, _ = self.world.pose
        return math.hypot(self.map.goal.x - x, self.map.goal.y - y)  # type: ignore[union-attr]

    def _action_change(self, act: np.ndarray) -> float:
        """The action-change reward term; nothing to compute when its weight is 0 (the default)."""
        weight = self.config.reward.action_change
        return weight * float(np.sum((act - self.prev_action) ** 2)) if weight else 0.0

    def _rewards(self, distance: float, success: bool, failed: bool, action_change: float) -> dict[str, float]:
        r = self.config.reward
        period = self.config.control_period
        near = max(0.0, 1.0 - self.clearance / r.proximity_distance)
        return {
            "progress": r.progress * (self.goal_distance - distance),
            "success": r.success if success else 0.0,
            "collision": r.collision if failed else 0.0,
            "time": r.time * period,
            "proximity": r.proximity * near * near * period,
            "action_change": action_change,
        }

    def _snapshot(self) -> Snapshot:
        g = self.map.goal  # type: ignore[union-attr]
        return Snapshot(
            pose_est=self.nav.pose,
            velocity_est=(self.nav.u, self.nav.v, self.nav.r),
            goal=(g.x, g.y, g.radius),
            head_angle=self.head_angle,
            prev_action=self.prev_action,
            time=self.time,
            image=self.image,
            detections=self.memory.recent(self.time),
            pings=self.last_pings,
        )

    def _info(self, success: bool, collided: bool, outside: bool, rewards: dict[str, float]) -> dict[str, Any]:
        return {
            "is_success": success,
            "collision": collided,
            "out_of_bounds": outside,
            "distance_to_goal": self.goal_distance,
            "clearance": self.clearance,
            "cost": float(self.clearance < self.config.reward.safety_distance),
            "rewards": rewards,
            "pose": self.world.pose,
            "pose_est": self.nav.pose,
            "time": self.time,
            "map_name": self.map.name,  # type: ignore[union-attr]
        }

    # -- rendering -----------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or 'human' to gym.make"
            )
            return None
        if self.renderer is None:
            from ..render import Renderer

            self.renderer = Renderer(self.config, human=self.render_mode == "human", fps=self.metadata["render_fps"])
        return self.renderer.draw(self)

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None


_NO_POINTS = np.zeros((0, 2))


def _sonar_origins(poses: np.ndarray, mount: float) -> np.ndarray:
    """Positions of the sonar head, ``mount`` metres ahead of the vehicle poses ``(n, 3)``."""
    out = poses[:, :2].copy()
    out[:, 0] += mount * np.cos(poses[:, 2])
    out[:, 1] += mount * np.sin(poses[:, 2])
    return out


def _interpolate(t: np.ndarray, t0: float, dt: float, poses: np.ndarray) -> np.ndarray:
    """Rows of ``poses`` sampled every ``dt`` from ``t0``, linearly interpolated at times ``t``.

    Headings are continuous (never wrapped) along an episode, so they interpolate like positions.
    """
    s = (t - t0) * (1.0 / dt)
    i = np.minimum(s.astype(np.intp), len(poses) - 2) if len(poses) > 1 else np.zeros(len(t), dtype=np.intp)
    w = (s - i)[:, None]
    a = poses[i]
    return a + w * (poses[np.minimum(i + 1, len(poses) - 1)] - a)
