"""Typed configuration of :class:`~sparus_gym.envs.sparus_msis.SparusMSISEnv`.

One frozen dataclass per component, with units in the field comments and validation in
``__post_init__``. :func:`make_config` merges nested dictionaries (from ``gym.make`` keyword
arguments, ``config={...}`` or a YAML file) into the defaults and rejects unknown keys by name.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, TypeVar, get_type_hints

from sparus_gym.checks import check_keys, check_type, merged, yaml_mapping
from sparus_gym.resources import shipped_file, shipped_names

__all__ = [
    "ACTION_MODES",
    "MAP_KEYS",
    "MAX_SUBSTEPS",
    "OBS_MODES",
    "PROGRESS_METRICS",
    "SHIPPED_ENV_KINDS",
    "ConfigError",
    "CurrentConfig",
    "DetectorConfig",
    "EnvConfig",
    "MemoryConfig",
    "NavigationConfig",
    "ObservationConfig",
    "RewardConfig",
    "SonarConfig",
    "UnknownKeyError",
    "VehicleConfig",
    "config_differences",
    "config_to_dict",
    "load_config",
    "make_config",
]


#: The observation modes (``obs_mode``); the env card describes each, and each names an observation type
#: (``sparus_gym.envs.observation.OBSERVATION_TYPES``) that declares what it needs of the simulation.
OBS_MODES = ("sectors", "image", "dict", "costmap", "costmap-drift", "sectors-route", "sectors-route-arcs")

#: What the action is (``action_mode``): the command itself, or a correction added to the DWA's command
#: (``sparus_gym.envs.actions``).
ACTION_MODES = ("direct", "dwa-residual")
#: How the progress reward measures the distance left to the goal (``sparus_gym.planning.progress``).
PROGRESS_METRICS = ("straight", "geodesic")
#: The config keys that choose the maps: a suite or map target sets its own.
MAP_KEYS = ("map", "map_params", "map_weights")

#: Most physics steps per agent step (``control_period / physics_period``).
MAX_SUBSTEPS = 10_000
#: The folders of ``configs/`` whose files :func:`load_config` finds by name: env configs, then the
#: condition presets (``sparus_gym.conditions``).
SHIPPED_ENV_KINDS = ("env", "conditions")


class ConfigError(ValueError):
    """A configuration value or key is invalid."""


class UnknownKeyError(ConfigError, TypeError):
    """A configuration key that does not exist. Also a ``TypeError``, what Python raises for an
    unexpected keyword argument: wrappers that probe optional keywords of ``gym.make`` (TorchRL's
    ``GymEnv`` tries ``frameskip``) take it for "not supported" and go on."""


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ConfigError(f"{name} must be a positive finite number, got {value!r}")


def _non_negative(name: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
        raise ConfigError(f"{name} must be a non-negative finite number, got {value!r}")


def _fraction(name: str, value: float, closed: bool) -> None:
    """``value`` in [0, 1] (``closed``) or [0, 1)."""
    inside = isinstance(value, int | float) and math.isfinite(value) and 0 <= value
    if not (inside and (value <= 1 if closed else value < 1)):
        raise ConfigError(f"{name} must be a number in [0, 1{']' if closed else ')'}, got {value!r}")


def _choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ConfigError(f"{name} must be one of {list(choices)}, got {value!r}")


@dataclass(frozen=True)
class VehicleConfig:
    """Sparus II 3-DOF model (surge, sway, yaw).

    Sources: dimensions, rigid + added masses and drag from the public Sparus II models of Elkholy
    (github.com/Elkholy2021/marine_modeling_sparus_II, ``Parameters.m``, ``Drag_Matrices.m``) and of the
    Université de Toulon course (github.com/AndreasKing-Goks/MIR_SPARUS-ROV-Dynamic-Modelling); thruster
    positions, the astern/ahead thrust ratio and the DVL noise from Stonefish's Sparus II scenario
    (github.com/miquelmassot/cola2_stonefish, ``scenarios/sparus2.scn``).
    """

    length: float = 1.6  # hull length [m]
    diameter: float = 0.23  # hull diameter [m]
    mass_surge: float = 54.1  # rigid-body + added mass in surge [kg]
    mass_sway: float = 122.4  # rigid-body + added mass in sway [kg]
    inertia_yaw: float = 26.7  # rigid-body + added inertia in yaw [kg m^2]
    damping_linear: tuple[float, float, float] = (3.0, 15.0, 3.0)  # X_u, Y_v [N s/m], N_r [N m s/rad]
    # X_uu, Y_vv [N s²/m²], N_rr of hull and antenna at the centre; the thruster housings come below
    damping_quadratic: tuple[float, float, float] = (36.4, 71.0, 19.0)
    thruster_x: float = -0.573  # longitudinal position of the two horizontal thrusters [m]
    thruster_sway_drag: float = 12.5  # cross-flow drag Y_vv of each thruster housing [N s²/m²]
    thrust_forward: float = 30.0  # maximum forward thrust of each horizontal thruster [N]
    thrust_reverse: float = 12.6  # maximum reverse thrust of each thruster [N] (0.42 of forward)
    thruster_arm: float = 0.17  # lateral offset of each horizontal thruster [m]
    thruster_time_constant: float = 0.8  # first-order thruster lag [s]
    max_surge: float = 1.0  # surge set-point for action +1 [m/s]
    max_reverse: float = 0.2  # surge set-point for action -1 [m/s] (backwards)
    max_yaw_rate: float = 0.5  # yaw-rate set-point for action ±1 [rad/s]
    surge_gains: tuple[float, float] = (60.0, 10.0)  # PI gains of the surge-velocity loop [N/(m/s)], [N/m]
    # PI gains of the yaw-rate loop [N m/(rad/s)], [N m/rad]: stiff enough to hold the heading against
    # the Munk moment at full speed (with (30, 5) a 0.08 rad/s disturbance at 1 m/s grew into a 0.18 rad/s turn)
    yaw_gains: tuple[float, float] = (100.0, 20.0)
    sonar_mount: float = 0.7  # sonar head ahead of the vehicle centre [m] (thesis URDF)

    def __post_init__(self) -> None:
        for f in ("length", "diameter", "mass_surge", "mass_sway", "inertia_yaw", "thrust_forward",
                  "thruster_arm", "thruster_time_constant", "max_surge", "max_yaw_rate"):
            _positive(f"vehicle.{f}", getattr(self, f))
        _non_negative("vehicle.thrust_reverse", self.thrust_reverse)
        _non_negative("vehicle.max_reverse", self.max_reverse)
        _non_negative("vehicle.sonar_mount", self.sonar_mount)
        _non_negative("vehicle.thruster_sway_drag", self.thruster_sway_drag)
        if not (isinstance(self.thruster_x, int | float) and math.isfinite(self.thruster_x)):
            raise ConfigError(f"vehicle.thruster_x must be a finite number, got {self.thruster_x!r}")
        if self.diameter >= self.length:
            raise ConfigError("vehicle.diameter must be smaller than vehicle.length")
        for name in ("damping_linear", "damping_quadratic"):
            values = getattr(self, name)
            if len(values) != 3:
                raise ConfigError(f"vehicle.{name} needs 3 values (surge, sway, yaw), got {values!r}")
            for v in values:
                _non_negative(f"vehicle.{name}", v)
        for name in ("surge_gains", "yaw_gains"):
            values = getattr(self, name)
            if len(values) != 2:
                raise ConfigError(f"vehicle.{name} needs 2 values (kp, ki), got {values!r}")
            for v in values:
                _non_negative(f"vehicle.{name}", v)
        top_speed = _steady_speed(2 * self.thrust_forward, self.damping_linear[0], self.damping_quadratic[0])
        if self.max_surge > top_speed:
            raise ConfigError(
                f"vehicle.max_surge={self.max_surge} m/s exceeds the top speed {top_speed:.2f} m/s "
                "that two thrusters can hold against the surge damping"
            )

    @property
    def hull_radius(self) -> float:
        """Half the hull diameter [m]."""
        return self.diameter / 2


def _steady_speed(force: float, linear: float, quadratic: float) -> float:
    """Speed at which ``linear * u + quadratic * u**2`` equals ``force``."""
    if quadratic == 0:
        return force / linear if linear > 0 else math.inf
    # The root of the quadratic written without linear**2, which overflows for huge (invalid) damping.
    return 2 * force / (linear + math.hypot(linear, 2 * math.sqrt(quadratic * force)))


@dataclass(frozen=True)
class SonarConfig:
    """Mechanically scanned imaging sonar (Tritech Miniking); defaults from the thesis's Table 4.1."""

    range: float = 50.0  # maximum range [m] (thesis ρ_max)
    bins: int = 100  # range bins per ping (0.5 m bins at 50 m)
    range_min: float = 0.5  # blanking range: bins closer than this read 0 [m]
    beam_width: float = 3.0  # horizontal beam width, -3 dB two-way [deg] (thesis α)
    beam_height: float = 40.0  # vertical aperture [deg] (thesis γ)
    step: float = 1.8  # mechanical step between pings [deg] (thesis β); Miniking: 0.225/0.45/0.9/1.8
    scan: str = "sector"  # "sector" (ping-pong between the limits) or "continuous" (360°)
    sector: tuple[float, float] = (-59.4, 59.4)  # sector limits, relative to the bow [deg]
    sub_rays: int = 7  # horizontal sub-rays across the beam width (0.44 m apart at 50 m)
    sound_speed: float = 1500.0  # [m/s]
    ping_overhead: float = 0.1  # ping period = (1 + overhead) * 2R/c + motor_step_time
    motor_step_time: float = 0.00025  # [s]
    intensity_model: str = "physical"  # "physical" or "thesis"
    # physical model
    absorption: float = 0.2  # absorption at 675 kHz in sea water [dB/m] (one way)
    backscatter_obstacle: float = -20.0  # Lambert backscatter strength μ of rock/concrete [dB]
    backscatter_seabed: float = -27.0  # Lambert backscatter strength μ of the seabed (Mackenzie) [dB]
    tvg_spreading: float = 20.0  # time-varied gain k in k·log10(r) + 2αr [dB]
    speckle_looks: float = 4.0  # Gamma(L, 1/L) speckle on echo intensity (L=1: exponential)
    noise_level: float = -110.0  # noise floor before TVG, referred to 1 m [dB]; grows with range after TVG
    ad_low: float = -62.0  # level mapped to intensity 0 [dB]
    ad_span: float = 45.0  # level span mapped to 0..255 [dB]
    # spurious echoes (fish, bubbles, a surface return): off at rate 0
    spurious_rate: float = 0.0  # probability that a ping returns one, at a uniformly drawn range [0..1]
    spurious_strength: float = -20.0  # its backscatter strength μ, over the whole vertical aperture [dB]
    spurious_length: float = 1.0  # its extent along the beam [m]

    def __post_init__(self) -> None:
        for f in ("range", "beam_width", "beam_height", "step", "sound_speed", "speckle_looks", "ad_span",
                  "spurious_length"):
            _positive(f"sonar.{f}", getattr(self, f))
        _fraction("sonar.spurious_rate", self.spurious_rate, closed=True)
        if not (isinstance(self.spurious_strength, int | float) and math.isfinite(self.spurious_strength)):
            raise ConfigError(f"sonar.spurious_strength must be a finite number, got {self.spurious_strength!r}")
        for f in ("range_min", "ping_overhead", "motor_step_time", "absorption", "tvg_spreading"):
            _non_negative(f"sonar.{f}", getattr(self, f))
        if not isinstance(self.bins, int) or isinstance(self.bins, bool) or self.bins < 2:
            raise ConfigError(f"sonar.bins must be an integer >= 2, got {self.bins!r}")
        if not isinstance(self.sub_rays, int) or isinstance(self.sub_rays, bool) or self.sub_rays < 1:
            raise ConfigError(f"sonar.sub_rays must be a positive integer, got {self.sub_rays!r}")
        if self.range_min >= self.range:
            raise ConfigError(f"sonar.range_min ({self.range_min}) must be below sonar.range ({self.range})")
        if self.range_min + self.spurious_length >= self.range:
            raise ConfigError(f"sonar.spurious_length ({self.spurious_length} m) must fit between sonar.range_min "
                              f"({self.range_min} m) and sonar.range ({self.range} m)")
        if self.beam_height >= 180:
            raise ConfigError(f"sonar.beam_height must be below 180 deg, got {self.beam_height}")
        _choice("sonar.scan", self.scan, ("sector", "continuous"))
        _choice("sonar.intensity_model", self.intensity_model, ("physical", "thesis"))
        if self.scan == "continuous":
            _whole_steps("360 deg (continuous scan)", 360.0, self.step)
        else:
            left, right = self.sector
            if not -180 <= left < right <= 180:
                raise ConfigError(f"sonar.sector must satisfy -180 <= left < right <= 180, got {self.sector!r}")
            _whole_steps(f"the sector {list(self.sector)}", right - left, self.step)

    @property
    def bin_length(self) -> float:
        """Length of one range bin [m]."""
        return self.range / self.bins

    @property
    def ping_period(self) -> float:
        """Time between pings [s]: two-way travel time over the range plus overheads."""
        return (1 + self.ping_overhead) * 2 * self.range / self.sound_speed + self.motor_step_time

    @property
    def head_positions(self) -> tuple[float, ...]:
        """Angles of the head positions of one sweep, relative to the bow [rad]."""
        if self.scan == "continuous":
            n = round(360.0 / self.step)
            return tuple(math.radians(-180.0 + i * self.step) for i in range(n))
        n = round((self.sector[1] - self.sector[0]) / self.step) + 1
        return tuple(math.radians(self.sector[0] + i * self.step) for i in range(n))


def _whole_steps(what: str, width: float, step: float) -> None:
    n = width / step
    if abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise ConfigError(
            f"sonar.step={step} deg does not divide {what} ({width:g} deg = {n:.3f} steps); "
            "the head moves in whole steps"
        )


@dataclass(frozen=True)
class DetectorConfig:
    """Obstacle detector on each sonar beam."""

    type: str = "thesis"  # "thesis" (peak followed by a shadow) or "threshold" (threshold and group)
    min_height: int = 110  # thesis: minimum peak intensity (detect_peaks mph) [0..255]
    min_distance: int = 2  # thesis: minimum separation between peaks (detect_peaks mpd) [bins]
    shadow_level: int = 0  # thesis: bins at or below this intensity are shadow [0..255]
    shadow_bins: int = 2  # thesis: a shadow is at least this many consecutive bins
    threshold: int = 110  # threshold detector: bins above this are echoes [0..255]
    gap_bins: int = 3  # threshold detector: a group ends after this many bins below threshold
    min_range: float = 1.0  # both: ignore echoes closer than this (ring-down) [m]

    def __post_init__(self) -> None:
        _choice("detector.type", self.type, ("thesis", "threshold"))
        for f in ("min_height", "shadow_level", "threshold"):
            v = getattr(self, f)
            if not isinstance(v, int) or isinstance(v, bool) or not 0 <= v <= 255:
                raise ConfigError(f"detector.{f} must be an integer in [0, 255], got {v!r}")
        for f in ("min_distance", "shadow_bins", "gap_bins"):
            v = getattr(self, f)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ConfigError(f"detector.{f} must be a positive integer, got {v!r}")
        _non_negative("detector.min_range", self.min_range)


@dataclass(frozen=True)
class MemoryConfig:
    """Memory of detections, kept in the dead-reckoned frame."""

    lifetime: float = 30.0  # a detection is forgotten after this long [s]
    capacity: int = 1024  # most detections kept (oldest dropped first)

    def __post_init__(self) -> None:
        _positive("memory.lifetime", self.lifetime)
        if not isinstance(self.capacity, int) or self.capacity < 1:
            raise ConfigError(f"memory.capacity must be a positive integer, got {self.capacity!r}")


@dataclass(frozen=True)
class NavigationConfig:
    """Dead reckoning from a DVL (ground velocity) and an AHRS (heading)."""

    drift: float = 0.01  # RMS position error per distance travelled (0.01 = 1 %); 0 disables drift
    velocity_noise: float = 0.0015  # DVL white noise [m/s] (Stonefish Sparus II model)
    # DVL bottom-lock dropouts, a two-state Markov process: off at fraction 0
    dropout_fraction: float = 0.0  # long-run fraction of the time without bottom lock [0..1)
    dropout_length: float = 10.0  # mean length of a dropout [s]

    def __post_init__(self) -> None:
        _non_negative("navigation.drift", self.drift)
        _non_negative("navigation.velocity_noise", self.velocity_noise)
        _fraction("navigation.dropout_fraction", self.dropout_fraction, closed=False)
        _positive("navigation.dropout_length", self.dropout_length)


@dataclass(frozen=True)
class CurrentConfig:
    """Ocean current: uniform mean plus a slow first-order Gauss–Markov variation, its mean direction
    turning at ``veer_rate``."""

    speed: float | None = None  # mean speed [m/s]; None: the map's current, else 0.1 m/s
    direction: float | None = None  # direction the water flows to [deg]; None: the map's, else random
    speed_sigma: float = 0.02  # stationary standard deviation of the speed variation [m/s]
    direction_sigma: float = 10.0  # stationary standard deviation of the direction variation [deg]
    time_constant: float = 120.0  # correlation time of the variation [s]
    # added to the mean speed, whichever sets it (``speed``, the map, or 0.1 m/s) [m/s]
    extra_speed: float = 0.0
    # steady rotation of the mean direction, clockwise or counter-clockwise as drawn each episode [deg/min]
    veer_rate: float = 0.0

    def __post_init__(self) -> None:
        if self.speed is not None:
            _non_negative("current.speed", self.speed)
        _non_negative("current.extra_speed", self.extra_speed)
        _non_negative("current.veer_rate", self.veer_rate)
        if self.direction is not None and not math.isfinite(self.direction):
            raise ConfigError(f"current.direction must be finite, got {self.direction!r}")
        _non_negative("current.speed_sigma", self.speed_sigma)
        _non_negative("current.direction_sigma", self.direction_sigma)
        _positive("current.time_constant", self.time_constant)


@dataclass(frozen=True)
class ObservationConfig:
    """Layout of the observation (see the env card)."""

    sectors: int = 24  # bearing sectors around the vehicle in the ``sectors`` mode
    max_detections: int = 128  # padded length of the detection list in the ``dict`` mode
    goal_scale: float = 100.0  # goal distance is divided by this and clipped to 1 [m]
    costmap_cells: int = 48  # the ``costmap`` mode's view is this many cells a side, centred on the vehicle
    costmap_resolution: float = 1.0  # size of a cell of that view [m]
    grid_resolution: float = 0.5  # size of a cell of the occupancy grid the view is sampled from [m]
    drift_time_constant: float = 30.0  # ``costmap-drift``: the current's estimate forgets readings this old [s]
    drift_turn_rate: float = 0.1  # ``costmap-drift``: DVL readings at this yaw rate or more are left out [rad/s]
    # ``sectors-route``: the route planned on the occupancy grid (sparus_gym.planning.route; the DWA's values)
    route_lookahead: float = 6.0  # the observed route point lies this far along the route [m]
    route_period: float = 2.0  # an env replans at most this often, and only when its grid changed [s]
    route_inscribed_radius: float = 0.45  # cells this close to an occupied one are impassable [m]
    route_inflation_radius: float = 2.5  # cells this close cost more to cross [m]
    route_cost_scaling: float = 3.0  # k of the inflation cost 252 exp(-k (d - inscribed radius)) [1/m]
    route_unknown_distance: float = 1.5  # unknown cells this close to an occupied one are impassable [m]
    route_edge_margin: float = 1.0  # cells this close to the operating area's edge are impassable [m]
    # ``sectors-route-arcs``: the fan of arcs rolled out on the occupancy grid (sparus_gym.planning.arcs;
    # the DWA's horizon)
    arc_count: int = 9  # arcs, their yaw rates evenly over [-max_yaw_rate, max_yaw_rate]
    arc_horizon: float = 6.0  # each arc is this long [s]
    arc_step: float = 0.25  # and sampled this often [s]
    arc_clearance: float = 0.7  # a sample this close to an occupied cell's centre is blocked: 0.45 + half a cell [m]
    arc_min_speed: float = 0.3  # the arcs hold the measured surge, or this when slower [m/s]

    def __post_init__(self) -> None:
        if not isinstance(self.sectors, int) or self.sectors < 4:
            raise ConfigError(f"observation.sectors must be an integer >= 4, got {self.sectors!r}")
        if not isinstance(self.max_detections, int) or self.max_detections < 1:
            raise ConfigError(f"observation.max_detections must be a positive integer, got {self.max_detections!r}")
        if not isinstance(self.costmap_cells, int) or not 2 <= self.costmap_cells <= 1024:
            raise ConfigError(f"observation.costmap_cells must be an integer in [2, 1024], got {self.costmap_cells!r}")
        _positive("observation.goal_scale", self.goal_scale)
        _positive("observation.costmap_resolution", self.costmap_resolution)
        _positive("observation.drift_time_constant", self.drift_time_constant)
        _positive("observation.drift_turn_rate", self.drift_turn_rate)
        for name in ("route_lookahead", "route_period", "route_inflation_radius", "route_cost_scaling"):
            _positive(f"observation.{name}", getattr(self, name))
        for name in ("route_inscribed_radius", "route_unknown_distance", "route_edge_margin"):
            _non_negative(f"observation.{name}", getattr(self, name))
        if not isinstance(self.arc_count, int) or self.arc_count < 2:
            raise ConfigError(f"observation.arc_count must be an integer >= 2, got {self.arc_count!r}")
        for name in ("arc_horizon", "arc_step", "arc_clearance", "arc_min_speed"):
            _positive(f"observation.{name}", getattr(self, name))
        if self.arc_step > self.arc_horizon:
            raise ConfigError(f"observation.arc_step ({self.arc_step}) must not exceed "
                              f"arc_horizon ({self.arc_horizon})")
        if self.route_inscribed_radius >= self.route_inflation_radius:
            raise ConfigError(f"observation.route_inscribed_radius ({self.route_inscribed_radius}) must be less than "
                              f"route_inflation_radius ({self.route_inflation_radius})")
        if not (isinstance(self.grid_resolution, int | float) and self.grid_resolution >= 0.05):
            raise ConfigError(f"observation.grid_resolution must be at least 0.05 m, got {self.grid_resolution!r}")


@dataclass(frozen=True)
class RewardConfig:
    """Reward terms; each is reported in ``info["reward_<term>"]``."""

    progress: float = 1.0  # per metre of true distance gained towards the goal
    progress_metric: str = "straight"  # that distance: "straight" to the goal, or "geodesic" through the true map
    success: float = 50.0  # on reaching the goal
    collision: float = -50.0  # on touching a collidable obstacle
    out_of_bounds: float = -50.0  # on leaving the operating area, a failure like a collision (no walls)
    time: float = -0.1  # per second
    proximity: float = -1.0  # per second, times (1 - clearance / proximity_distance)²
    proximity_distance: float = 3.0  # true clearance below which the proximity penalty applies [m]
    action_change: float = 0.0  # per step, times the squared change of the action (both components summed)
    safety_distance: float = 1.0  # ``info["cost"]`` is 1 when the true clearance is below this [m]

    def __post_init__(self) -> None:
        for f in ("progress", "success", "collision", "out_of_bounds", "time", "proximity", "action_change"):
            v = getattr(self, f)
            if not isinstance(v, int | float) or not math.isfinite(v):
                raise ConfigError(f"reward.{f} must be a finite number, got {v!r}")
        _choice("reward.progress_metric", self.progress_metric, PROGRESS_METRICS)
        _positive("reward.proximity_distance", self.proximity_distance)
        _non_negative("reward.safety_distance", self.safety_distance)


@dataclass(frozen=True)
class EnvConfig:
    """Everything :class:`SparusMSISEnv` needs; see the env card for the meaning of each part."""

    map: str = "random"  # "random" (a family each episode), a family name, a shipped map name or a YAML path
    map_params: dict[str, Any] = field(default_factory=dict)  # {"rocks": {...}, "columns": {...}} generator params
    map_weights: dict[str, float] = field(default_factory=dict)  # map="random": {family: weight}, unnamed ones 1
    obs_mode: str = "sectors"  # one of OBS_MODES
    action_mode: str = "direct"  # one of ACTION_MODES
    control_period: float = 0.5  # time between agent actions [s]
    physics_period: float = 0.1  # vehicle controller and physics step [s] (COLA2 runs at 10 Hz)
    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    sonar: SonarConfig = field(default_factory=SonarConfig)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    memory: MemoryConfig = field(default_factory=MemoryConfig)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    current: CurrentConfig = field(default_factory=CurrentConfig)
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.map, str) or not self.map:
            raise ConfigError(f"map must be a non-empty string, got {self.map!r}")
        _choice("obs_mode", self.obs_mode, OBS_MODES)
        _choice("action_mode", self.action_mode, ACTION_MODES)
        if self.action_mode != "direct" and self.obs_mode == "sectors":
            raise ConfigError(f"action_mode {self.action_mode!r} shows the planner's command under the observation's "
                              "'assist' key, so it needs a dict obs_mode, not 'sectors'")
        _positive("control_period", self.control_period)
        _positive("physics_period", self.physics_period)
        n = self.control_period / self.physics_period
        # Every physics step of an agent step is kept (the poses of the pings): bound their number.
        if not n <= MAX_SUBSTEPS:
            raise ConfigError(f"control_period / physics_period must be at most {MAX_SUBSTEPS} physics steps per "
                              f"agent step, got {self.control_period} s / {self.physics_period} s")
        if abs(n - round(n)) > 1e-6:
            raise ConfigError(
                f"control_period ({self.control_period} s) must be a whole multiple of "
                f"physics_period ({self.physics_period} s)"
            )
        if not isinstance(self.map_params, dict):
            raise ConfigError(f"map_params must be a mapping, got {self.map_params!r}")
        if not isinstance(self.map_weights, dict):
            raise ConfigError(f"map_weights must be a mapping, got {self.map_weights!r}")
        if self.map_weights and self.map != "random":
            raise ConfigError(f"map_weights weigh the families of map='random'; map is {self.map!r}")
        for family, weight in self.map_weights.items():
            if isinstance(weight, bool) or not isinstance(weight, int | float) or not (
                    math.isfinite(weight) and weight >= 0):
                raise ConfigError(f"map_weights.{family} must be a finite number >= 0, got {weight!r}")

    @property
    def substeps(self) -> int:
        """Physics steps per agent step."""
        return round(self.control_period / self.physics_period)


T = TypeVar("T")


def _build(cls: type[T], values: dict[str, Any], path: str) -> T:
    """Build dataclass ``cls`` from ``values``, recursing into nested dataclasses."""
    if not isinstance(values, dict):
        raise ConfigError(f"{path or 'config'} must be a mapping, got {values!r}")
    hints = get_type_hints(cls)
    valid = sorted(f.name for f in fields(cls))  # type: ignore[arg-type]
    try:
        check_keys(values, valid, where=path, what="config key", error=UnknownKeyError)
    except UnknownKeyError as exc:
        if path:
            raise
        # At the top, a config key is a keyword of the env's constructor: say it as Python would, too.
        first = next(k for k in values if k not in valid)
        raise UnknownKeyError(f"got an unexpected keyword argument {str(first)!r}: {exc}") from None
    kwargs: dict[str, Any] = {}
    for key, value in values.items():
        sub = hints[key]
        name = f"{path}.{key}" if path else key
        if dataclasses.is_dataclass(sub):
            kwargs[key] = _build(sub, value, name)  # type: ignore[arg-type]
        else:
            kwargs[key] = check_type(value, sub, name, ConfigError)
    return cls(**kwargs)


def config_to_dict(config: Any) -> dict[str, Any]:
    """Plain, YAML-ready dictionary of a config dataclass (tuples become lists)."""

    def plain(v: Any) -> Any:
        if isinstance(v, tuple | list):
            return [plain(x) for x in v]
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        return v

    return {k: plain(v) for k, v in dataclasses.asdict(config).items()}


def config_differences(a: EnvConfig, b: EnvConfig, ignore: tuple[str, ...] = ()) -> dict[str, tuple[Any, Any]]:
    """The fields whose values differ, by dotted name: ``{name: (in a, in b)}``; a name in ``ignore``
    leaves out that field or section."""

    def flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in d.items():
            if isinstance(v, dict) and k not in MAP_KEYS:
                out.update(flat(v, f"{prefix}{k}."))
            else:
                out[f"{prefix}{k}"] = v
        return out

    fa, fb = flat(config_to_dict(a)), flat(config_to_dict(b))
    skipped = tuple(f"{name}." for name in ignore)
    return {k: (fa[k], fb[k]) for k in fa if k not in ignore and not k.startswith(skipped) and fa[k] != fb[k]}


def make_config(config: EnvConfig | dict[str, Any] | str | Path | None = None, **overrides: Any) -> EnvConfig:
    """Merge ``config`` and keyword ``overrides`` (applied last) into the defaults and validate.

    ``config`` is an :class:`EnvConfig`, a mapping, or a shipped env config's name or a YAML file's
    path (as ``--env-config`` takes). Nested parts are given as dictionaries, e.g.
    ``make_config(sonar={"range": 30.0})``.
    """
    if isinstance(config, str | Path):
        config = load_config(config)
    if isinstance(config, EnvConfig):
        base = config_to_dict(config)
    elif config is None:
        base = {}
    elif isinstance(config, dict):
        base = config
    else:
        raise ConfigError(f"config must be a mapping, an EnvConfig, or an env config's name or path, got "
                          f"{type(config).__name__}")
    return _build(EnvConfig, merged(base, overrides, MAP_KEYS), "")


def load_config(spec: str | Path) -> EnvConfig:
    """Load an env config from a YAML file of (partial) overrides, or a shipped one by name.

    Shipped configs live in ``configs/env/`` (e.g. ``thesis``, ``stress-current``) and, the condition
    presets of :mod:`sparus_gym.conditions`, in ``configs/conditions/`` (e.g. ``current-3``).
    """
    shipped, source = None, str(spec)
    if not Path(spec).suffix and not Path(spec).exists():
        for kind in SHIPPED_ENV_KINDS:
            shipped = shipped_file(kind, str(spec))
            if shipped is not None:
                source = f"configs/{kind}/{spec}.yaml"
                break
    try:
        text = shipped.read_text() if shipped is not None else Path(spec).read_text()
    except OSError as exc:
        names = [name for kind in SHIPPED_ENV_KINDS for name in shipped_names(kind)]
        raise ConfigError(f"{source}: cannot read env config ({exc.strerror}); shipped: {names}") from exc
    data = yaml_mapping(text, source, ConfigError, empty=True)
    try:
        return make_config(data)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from exc
