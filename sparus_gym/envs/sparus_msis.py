"""``SparusMSIS-v0``: sonar-based obstacle avoidance by a Sparus II AUV with a Miniking MSIS."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle
from numba import njit

from sparus_gym.config import EnvConfig, make_config
from sparus_gym.envs.simulation import CLEARANCE_CAP, REWARD_TERMS, Simulation
from sparus_gym.envs.stepping import REWARD_KEYS, info_columns, step_infos
from sparus_gym.maps import Map

__all__ = ["CLEARANCE_CAP", "REWARD_KEYS", "SparusMSISEnv", "check_actions", "info_columns", "reward_terms", "row_of",
           "step_infos"]


class SparusMSISEnv(gym.Env, EzPickle):
    """
    ## Description

    A Sparus II AUV crosses a site — a rock field, a breakwater of columns, concave bays, piles in a
    strong current, dense clutter, rocks mostly below its keel — at a fixed altitude above a flat
    seabed, to a goal, seeing only through a mechanically scanned imaging sonar (a Tritech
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
    thrusters (30 N ahead, 12.6 N astern, 0.8 s lag) limit how fast it follows. A turn at speed needs
    more thrust difference than full surge leaves, so the controller gives up surge to hold the
    yaw rate (full surge at 0.5 rad/s settles at 0.72 m/s); turning in place, reverse thrust caps the
    rate at 0.36 rad/s.

    With `action_mode="dwa-residual"` (default `"direct"`) the action is a correction: each env runs
    the thesis's DWA stack (`sparus_gym.planning.move_base`) on what it would observe driving alone, the vehicle is
    sent the DWA's command plus the action, clipped to [-1, 1], and the observation shows the DWA's
    command under `assist=Box(-1, 1, (2,))` (residual policy learning, `sparus_gym.envs.actions`). A zero
    action drives exactly as the DWA does. It needs a dict `obs_mode`, and costs the DWA's decision
    per step.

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
      as [sonar x, y, world bearing, free range, valid, detection range] in the navigation frame, for
      ray-clearing costmaps: the free range is how far the beam showed open water, to its nearest
      detection or to where its echo fell into shadow, past which it saw nothing; the detection range
      is its nearest detection's, 0 for none), `pose` (estimated x, y [m], yaw [rad]), `goal` (x, y,
      radius), `area` (width and height of the operating area: leaving `[0, w] × [0, h]` ends the
      episode) and `dvl_lock` (1 while the DVL has bottom lock, 0 while the navigator dead-reckons on
      its last reading: `navigation.dropout_fraction`). Goal and area are mission knowledge the vehicle
      has before it starts; the obstacles are not.
    - `costmap`: `Dict(costmap=Box(0, 255, (2, 48, 48), uint8), nav=...)`: a heading-up view, 48 m a
      side in 1 m cells, of an occupancy grid (0.5 m cells) that the beams paint all episode long as
      move_base's obstacle layer does (cleared as far as each beam showed open water, the detection
      marked; an occupied cell cleared only by a beam through its middle). Channel 0: occupied, or outside the
      operating area; channel 1: cleared by a beam. Row 0 lies ahead, column 0 to port. The other modes
      forget a detection after 30 s; this one keeps what the planner baselines keep. For
      `MultiInputPolicy` (SB3's NatureCNN needs at least 36 cells a side; `observation.costmap_cells`,
      `costmap_resolution` and `grid_resolution` set the view).
    - `costmap-drift`: `costmap`, with two more `nav` values (12): the current estimated from the DVL's
      sway over ground, along and across the estimated heading / 1 m/s. Across its heading nothing
      holds the vehicle, so each reading outside a turn (yaw rate under 0.1 rad/s) gives the current's
      component across the heading; a least-squares fit over the headings held in the last 30 s
      (`observation.drift_time_constant`) gives the vector. It is the estimate the `dwa` baseline makes
      and plans with; one reading of the DVL gives only its component across the heading.
    - `sectors-route`: `Dict(sectors=Box(0, 1, (24,)), nav=Box(-1, 1, (12,)), route=Box(-1, 1, (3,)))`:
      the `sectors`, `nav` with the current's estimate of `costmap-drift`, and `route`: sin and cos of
      the bearing, from the estimated heading, of the point 6 m (`observation.route_lookahead`) along
      the cheapest route to the goal through the occupancy grid of `costmap`, and the route's detour
      (its cost / the straight distance - 1, clipped to [0, 1]; 1 when the sonar has closed every way).
      The route is the DWA's global plan (`sparus_gym.planning.route`): navfn's Dijkstra with costmap_2d's
      inflation, unknown cells free except within 1.5 m of an occupied one, replanned when the grid
      changes, at most every 2 s. For `MultiInputPolicy`.
    - `sectors-route-arcs`: `sectors-route` and `arcs=Box(0, 1, (9,))`: for 9 yaw rates from -0.5 to
      +0.5 rad/s (starboard to port, `observation.arc_count`), the share of a 6 s arc (the DWA's rollout
      horizon, `arc_horizon`) at the measured surge (0.3 m/s at least), drifting with the current's
      estimate, that the vehicle could follow before it comes within 0.7 m (`arc_clearance`) of an
      occupied cell of the grid or leaves the operating area (`sparus_gym.planning.arcs`). For `MultiInputPolicy`.

    ## Rewards

    Per step, each term also reported as `info["reward_<term>"]`: `progress` +1 per metre of true
    distance gained towards the goal (straight to its centre; with `reward.progress_metric="geodesic"`,
    along the shortest path the hull can take through the true map, on 0.25 m cells, so that a detour
    to an opening pays: training-time shaping, `sparus_gym.planning.progress`); `success` +50 on arrival;
    `collision` -50 on touching a collidable obstacle; `out_of_bounds` -50 on leaving the map's bounds
    (a hull that does both at once has collided: only `collision` is paid); `time` -0.1 per second; `proximity`
    -(1 - clearance / 3 m)² per second while the true clearance is under 3 m; `action_change`
    `reward.action_change` (default 0) times |a_t - a_(t-1)|², a smoothness term for training.

    ## Starting State

    The vehicle starts at rest at the map's start pose. Each episode draws from `np_random`: the map
    (unless fixed by `map=`), the current direction when neither config nor map sets it, the
    navigation drift, the sonar head's starting position, the current variation and the speckle; with
    a condition factor on, also the veer's sense, the DVL's lock and the spurious echoes (from a generator
    of their own, derived from `np_random` without drawing from it).

    ## Episode End

    Terminated on reaching the goal circle (`info["is_success"]`), on touching a collidable obstacle
    (`info["collision"]`) or on leaving the map's bounds (`info["out_of_bounds"]`, a failure like a
    collision: the world has no walls). Truncated by the `TimeLimit` set at registration (1200 steps
    = 600 s; a 105 m route at 0.3 m/s fits).

    ## Arguments

    `gym.make("SparusMSIS-v0", render_mode=None, config=None, **overrides)`: `config` is a mapping,
    an `EnvConfig`, or a shipped env config's name or a YAML file's path (`config="thesis"`), and
    keyword overrides are applied on top, nested as dictionaries, e.g.
    `gym.make("SparusMSIS-v0", map="columns", obs_mode="image", sonar={"intensity_model": "thesis"},
    current={"speed": 0.5})`. Unknown keys raise `UnknownKeyError` naming them and the valid ones: a
    `ValueError` like every config error and also a `TypeError`, as Python raises for an unexpected
    keyword (wrappers that probe optional keywords, such as TorchRL's `GymEnv`, rely on it). `map`
    is `"random"` (a family drawn each episode), a generated family (`"rocks"`, `"columns"`, `"traps"`, `"currents"`,
    `"clutter"`, `"decoys"`, or `"composed"`, for training only), a shipped map name (`stone-field`,
    `breakwater`) or a YAML map path.
    Under `"random"`, `map_weights={"columns": 3, "currents": 3}` draws the families in proportion to
    their weights (a family not named weighs 1, but `composed` 0; a weight of 0 leaves it out); without
    it each of the six benchmark families is equally likely.
    `reset(options={"map_seed": s})` fixes the generated map (the evaluation suites use seeds from 2e9
    upwards; training draws below 1e9). See `sparus_gym.config` for every field.

    `info` has the same keys after `reset` as after every step, each a number (a Python bool or
    float) or a pose, so that vector envs (Gymnasium's, TorchRL's `GymEnv(..., num_envs=N)`) batch
    them into plain arrays: `is_success`, `collision`, `out_of_bounds`, `distance_to_goal` (true),
    `clearance` (true distance from the hull to the nearest collidable obstacle, capped at 10 m),
    `cost` (1 when the clearance is under the 1 m safety distance), `reward_progress`,
    `reward_success`, `reward_collision`, `reward_out_of_bounds`, `reward_time`, `reward_proximity`,
    `reward_action_change` (the reward's terms, summing to it; 0.0 after a reset;
    `sparus_gym.envs.sparus_msis.reward_terms(info)` gathers them by term name), `pose` (true x, y [m]
    and yaw [rad], counter-clockwise from +x, a float64 array of shape (3,); map files give headings
    in degrees), `pose_est` (the navigation estimate, the same units and type), `dvl_lock` (whether the
    DVL had bottom lock at the end of the step; always with the default `navigation.dropout_fraction` 0)
    and `time` [s]. The episode's map is `env.unwrapped.map` (its name `.name`).

    Condition presets make the sea and the sensors harder, factor by factor and level by level
    (`sparus_gym.conditions`: a stronger, veering current; more drift and DVL dropouts; heavier speckle,
    more noise, spurious echoes): `gym.make("SparusMSIS-v0", config="current-3")`.

    ## Vector env

    `gym.make_vec("SparusMSIS-v0", num_envs=N, **same keywords)` returns
    :class:`~sparus_gym.envs.SparusMSISVectorEnv`: the same simulation core with N rows. Env i reset
    with seed s there follows exactly the trajectory of this env reset with seed s.

    ## Version History

    The id stays `v0` below sparus-gym 1.0; `CHANGELOG.md` has each release's changes in full.

    - 0.13.0: `info` holds numbers and poses only, the same keys at reset (`reward_<term>`); beams
      clear the occupancy grid only as far as they saw open water; `dict`'s `beams` gain the
      detection range; `dict` and `info` gain `dvl_lock`; the condition factors (`current.extra_speed`,
      `veer_rate`, `navigation.dropout_fraction`, `dropout_length`, `sonar.spurious_*`, all off by default).
    - 0.12.0: the DWA under `action_mode="dwa-residual"` may take another equally cheap plan.
    - 0.11.0: `action_mode="dwa-residual"`.
    - 0.10.0: `map_weights`; `reward.progress_metric="geodesic"`.
    - 0.9.0, 0.8.0, 0.7.0, 0.6.0: the observation modes `sectors-route-arcs`, `sectors-route`,
      `costmap-drift`, `costmap`.
    - 0.5.0: `config=` takes a shipped env config's name or a YAML path; unknown keywords raise.
    - 0.4.0: the velocity controller's anti-windup per axis; an `out_of_bounds` reward term.
    - 0.3.0: four new map families and a new `columns`; `dict` gains `area`.
    - 0.2.0: one batched simulation core; exact clearance.
    - 0.1.0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self, render_mode: str | None = None, config: EnvConfig | dict[str, Any] | str | None = None, **overrides: Any
    ) -> None:
        EzPickle.__init__(self, render_mode, config, **overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self.config = make_config(config, **overrides)
        #: The simulation core, a batch of one; the `TimeLimit` of `gym.make` truncates.
        self.sim = Simulation(self.config)
        self.observation_space = self.sim.observation.space()
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.renderer: Any = None
        self._started = False

    @property
    def map(self) -> Map | None:
        """The true map of the episode (None before the first reset)."""
        return self.sim.maps[0]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        self.sim.reset(0, self.np_random, options)
        self._started = True
        obs = row_of(self.sim.observe(), 0)
        info = step_infos(self.sim, None)[0]
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        if not self._started:
            raise RuntimeError("call reset() before step()")
        result = self.sim.step(check_actions(action, 1, single=True))
        obs = row_of(self.sim.observe(), 0)
        info = step_infos(self.sim, result)[0]
        if self.render_mode == "human":
            self.render()
        return obs, float(result.reward[0]), bool(result.terminated[0]), False, info

    # -- rendering -----------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or 'human' to gym.make"
            )
            return None
        if self.renderer is None:
            from sparus_gym.envs.render import Renderer

            self.renderer = Renderer(self.config, human=self.render_mode == "human", fps=self.metadata["render_fps"])
        return self.renderer.draw(self.sim.render_state(0))

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None


def check_actions(action: Any, n: int, single: bool = False) -> np.ndarray:
    """``action`` (shape ``(2,)`` for a ``single`` env, else ``(n, 2)``) as an ``(n, 2)`` float array
    clipped to [-1, 1]; anything but numbers, a wrong shape, NaN or infinity raises ``ValueError``."""
    try:
        act = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"action must be an array of numbers, got {action!r}") from None
    shape = (2,) if single else (n, 2)
    if act.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {act.shape}")
    out = np.empty((n, 2))
    if not _clip(act.reshape(n, 2), out):
        raise ValueError(f"action contains NaN or infinity: {act.tolist()}")
    return out


@njit(cache=True)
def _clip(act, out):  # pragma: no cover - compiled
    """``act`` clipped to [-1, 1] into ``out``; False if any entry is NaN or infinite."""
    for i in range(act.shape[0]):
        for k in range(act.shape[1]):
            a = act[i, k]
            if not math.isfinite(a):
                return False
            out[i, k] = min(max(a, -1.0), 1.0)
    return True


def row_of(obs: Any, i: int) -> Any:
    """Env ``i``'s observation out of a batch of them."""
    if isinstance(obs, dict):
        return {k: v[i] for k, v in obs.items()}
    return obs[i]


def reward_terms(info: dict[str, Any]) -> dict[str, Any]:
    """The reward's terms out of an info (a single env's, or a vector env's arrays), by term name."""
    return {term: info[key] for term, key in zip(REWARD_TERMS, REWARD_KEYS, strict=True)}
