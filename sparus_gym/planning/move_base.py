"""The thesis's navigation stack as move_base runs it: sonar costmap, global Dijkstra plan, DWA, recoveries.

Data flow per decision: the ``dict`` observation's beams update the costmap (clear along each beam,
mark its detection); the global planner (Dijkstra, navfn costs) replans when the map changed under
the plan or every ``replan_period``; the Dynamic Window Approach samples (surge, yaw-rate) pairs
reachable within one control period under the vehicle's acceleration limits, rolls each out for
``sim_time``, rejects rollouts whose hull comes within the inscribed radius of a lethal cell or of the
operating area's edge, and scores the rest with move_base's critics (path distance, goal distance,
obstacle cost, in metres) plus oscillation suppression. With no admissible command, or no progress for
``oscillation_timeout``, it runs its recoveries and gives up honestly when they are exhausted.

Where it departs from move_base, and why (each a failure seen on this benchmark's maps):

- The costmap is the whole operating area (``area`` in the observation: the mission's bounds, known
  before the start; the obstacles are not), like move_base's static map layer, instead of a window
  around start and goal: a gap outside that window would not exist for the planner.
- Unknown space is free for the planner, except within ``unknown_obstacle_distance`` of an obstacle
  seen: a hole between the columns the sonar has picked out of a breakwater is a gap it has not seen
  through, not an opening; an opening is a gap beams have cleared. Planning through such holes drives
  the vehicle along a row into columns the sonar has not yet returned.
- The water in a detection's acoustic shadow, ``shadow_depth`` behind it, plans as blocked while a way
  round it exists (the thesis's evidence of an obstacle is a peak followed by a shadow). A wall seen at
  grazing incidence returns only every few metres; each return's shadow runs on along its face and
  closes the gap to the next, which a plan into a bay would otherwise take to the water behind the
  wall. Where no way round the shadows exists, the plan crosses them at the highest passable cost.
- Rollouts add the drift of the current. The vehicle's controller holds the DVL's surge over ground
  at the set-point, but nothing holds its sway: across its heading the vehicle drifts with the current.
  The current (a world-frame vector) is estimated by exponentially forgotten least squares from the
  DVL's sway over ground at the headings the vehicle has held, and each rollout step moves at the
  sampled surge along its heading plus the current's component across it, plus the sideslip through
  the water the DVL measures now (after a turn the hull keeps sliding), decaying with the sway time
  constant. move_base assumes the robot goes where it points.
- Rollouts follow the vehicle's response: surge and yaw rate reach the sampled set-points along
  first-order lags fitted to the Sparus II's step responses, where move_base holds the sampled
  velocity from the first instant. A yaw rate takes some 2 s to build up, and rollouts that turn at
  once pass obstacles the vehicle then clips.
- With no admissible command, move_base stops and waits for a replan. The vehicle stops too when the
  hull stays clear while it waits, but a cross current carries a stopped Sparus II on (its controller
  holds a zero surge over ground, nothing holds its sway), so where it would not, it takes the command,
  ahead or astern, whose rollout keeps the most clearance.
- The critics' distances to the plan and to the local goal are measured over the free cells of a
  local window (base_local_planner's MapGrid), not in straight lines: a straight-line goal distance
  pulls the vehicle towards a local goal on the far side of a wall, into the bay it has to leave.
- Recoveries for dead ends: the vehicle first backs out along its stern (it came in that way),
  steering the stern away from the walls, until it can pivot, and the place where it got stuck is
  marked as a dead end, which the global planner then crosses only at the highest non-lethal cost, so
  the next plan leaves the bay instead of pushing into it; then move_base's own recoveries follow
  (conservative reset, rotate, aggressive reset, rotate). As move_base's RotateRecovery, a rotation
  stops where it would touch something.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numba import njit
from scipy import ndimage

from sparus_gym.checks import check_parameters, yaml_mapping
from sparus_gym.planning.costmap import LETHAL, SHADOW, UNKNOWN, SonarCostmap
from sparus_gym.planning.global_planner import grid_path
from sparus_gym.planning.platform import Platform
from sparus_gym.planning.route import distance_field, plan_passable
from sparus_gym.resources import shipped_file
from sparus_gym.sim.navigation import CurrentEstimator

__all__ = ["FROM_ENV", "DWAParams", "MoveBase", "shipped_params", "stack_digest"]


@dataclass(frozen=True)
class DWAParams:
    """Parameters of the stack; move_base names where they exist. Values: ``configs/baselines/dwa.yaml``."""

    #: Sane ranges: zeros that divide, and values that would size a grid beyond memory, are refused.
    BOUNDS: ClassVar[dict[str, tuple[float, float]]] = {
        "resolution": (0.05, 2.0),
        "footprint_padding": (0.0, 5.0),
        "inflation_radius": (0.0, 20.0),
        "area_margin": (0.0, 10.0),
        "cost_scaling_factor": (0.0, 100.0),
        "unknown_obstacle_distance": (0.0, 20.0),
        "shadow_depth": (0.0, 20.0),
        "mark_lifetime": (0.0, 10000.0),
        "persist_hits": (1, 100),
        "margin_per_metre": (0.0, 1.0),
        "dropout_drift": (0.0, 5.0),
        "off_course_distance": (0.0, 100.0),
        "min_vel_x": (0.0, 5.0),
        "acc_lim_x": (0.001, 10.0),
        "acc_lim_theta": (0.001, 10.0),
        "min_vel_trans": (0.0, 5.0),
        "min_vel_theta": (0.0, 5.0),
        "vx_samples": (2, 100),
        "vth_samples": (2, 200),
        "sim_time": (0.1, 60.0),
        "sim_step": (0.01, 5.0),
        "path_distance_bias": (0.0, 1000.0),
        "goal_distance_bias": (0.0, 1000.0),
        "occdist_scale": (0.0, 1000.0),
        "forward_point_distance": (0.0, 10.0),
        "local_goal_distance": (0.1, 200.0),
        "local_costmap_size": (2.0, 200.0),
        "replan_period": (0.1, 1000.0),
        "oscillation_reset_dist": (0.0, 50.0),
        "controller_patience": (0.0, 1000.0),
        "oscillation_timeout": (0.0, 10000.0),
        "oscillation_distance": (0.0, 50.0),
        "conservative_reset_dist": (0.0, 200.0),
        "aggressive_reset_dist": (0.0, 200.0),
        "backout_distance": (0.0, 100.0),
        "dead_end_radius": (0.0, 100.0),
        "surge_time_constant": (0.0, 100.0),
        "yaw_time_constant": (0.0, 100.0),
        "drift_time_constant": (0.1, 10000.0),
        "sway_time_constant": (0.1, 1000.0),
    }

    resolution: float  # costmap cell [m]
    footprint_padding: float  # the inscribed radius is the hull's plus this (cell rounding, sideslip) [m]
    inflation_radius: float  # [m]
    area_margin: float  # the hull keeps this much more from the area's edge than from obstacles (drift) [m]
    cost_scaling_factor: float  # Nav2's k in 252 exp(-k (d - r_inscribed))
    unknown: str  # "free" (track_unknown_space false) or "forbidden" (only discovered cells)
    unknown_obstacle_distance: float  # with "free": unknown cells this close to a lethal cell plan as blocked [m]
    shadow_depth: float  # unknown cells this far behind a detection, in its shadow, plan as blocked [m]
    mark_lifetime: float  # a lethal cell marked fewer than persist_hits times fades after this long (0: never) [s]
    persist_hits: int  # marks after which a lethal cell stays until a beam clears it
    margin_per_metre: float  # the hull keeps this much more from a mark per metre run since it was made [m/m]
    dropout_drift: float  # and this much more per second run without the DVL's bottom lock since [m/s]
    off_course_distance: float  # replan when this far from the plan (0: only when it is blocked or due) [m]
    min_vel_x: float  # no reversing, as move_base's default
    acc_lim_x: float  # surge acceleration the Sparus II reaches within a control period [m/s²]
    acc_lim_theta: float  # [rad/s²]
    min_vel_trans: float  # no "creep" sample slower than this unless it turns
    min_vel_theta: float  # [rad/s]
    window_from: str  # centre the dynamic window on the "measured" velocity or the last "command"
    vx_samples: int
    vth_samples: int
    sim_time: float  # rollout horizon [s]
    sim_step: float  # rollout time step [s]
    path_distance_bias: float
    goal_distance_bias: float
    occdist_scale: float
    forward_point_distance: float  # the "nose" point ahead of the centre [m]
    local_goal_distance: float  # the local goal is this far along the plan [m]
    local_costmap_size: float  # width of the square window around the vehicle the critics' grid covers [m]
    replan_period: float  # [s]
    oscillation_reset_dist: float  # [m]
    controller_patience: float  # stuck this long before a recovery [s]
    oscillation_timeout: float  # no progress of oscillation_distance for this long starts a recovery [s]
    oscillation_distance: float  # [m]
    conservative_reset_dist: float  # [m]
    aggressive_reset_dist: float  # [m]
    backout_distance: float  # a back-out reverses along the stern until the hull can pivot, this far at most [m]
    dead_end_radius: float  # cells this close to where a recovery began cost the most to plan through [m]
    drift_time_constant: float  # the current's estimate forgets readings this old [s]
    surge_time_constant: float  # in the rollouts the surge nears its set-point with this lag (0: at once) [s]
    yaw_time_constant: float  # and the yaw rate its set-point with this one [s]
    sway_time_constant: float  # sideslip through the water decays this fast in the rollouts [s]

    def __post_init__(self) -> None:
        if self.window_from not in ("measured", "command"):
            raise ValueError(f"dwa.window_from must be 'measured' or 'command', got {self.window_from!r}")
        if self.unknown not in ("free", "forbidden"):
            raise ValueError(f"dwa.unknown must be 'free' or 'forbidden', got {self.unknown!r}")


#: Parameters that belong to the env, not the planner, with the env config field the planner reads
#: instead; a parameter file that sets one is refused, naming that field.
FROM_ENV = {
    "sonar_range": "sonar.range",
    "max_vel_x": "vehicle.max_surge",
    "max_vel_theta": "vehicle.max_yaw_rate",
    "backout_speed": "vehicle.max_reverse",
    "control_period": "control_period",
    "hull_half_length": "vehicle.length and vehicle.diameter",
    "inscribed_radius": "vehicle.diameter (the DWA adds footprint_padding)",
}

def shipped_params() -> dict[str, Any]:
    """The shipped parameters of the stack, ``configs/baselines/dwa.yaml``."""
    file = shipped_file("baselines", "dwa")
    assert file is not None, "configs/baselines/dwa.yaml is shipped with the package"
    return yaml_mapping(file.read_text(), "configs/baselines/dwa.yaml")


def stack_digest() -> str:
    """A digest of the stack as shipped: the planning package's code and ``configs/baselines/dwa.yaml``.
    Scores of an agent that drives on the DWA (the ``dwa-residual`` action mode) hold only for the
    stack they were measured with; any change to either, comments included, calls for a re-score."""
    from importlib import resources

    digest = hashlib.sha256()
    package = resources.files("sparus_gym.planning")
    for name in sorted(f.name for f in package.iterdir() if f.name.endswith(".py")):
        digest.update(name.encode() + b"\0" + (package / name).read_bytes())
    file = shipped_file("baselines", "dwa")
    assert file is not None, "configs/baselines/dwa.yaml is shipped with the package"
    digest.update(b"dwa.yaml\0" + file.read_bytes())
    return digest.hexdigest()[:16]


_RECOVERIES = ("back_out", "conservative_reset", "rotate", "aggressive_reset", "rotate")
#: Planning cost of a dead end's cells: the highest a cell can have and stay passable (costmap_2d's 252).
_DEAD_END_COST = 252.0


class MoveBase:
    """move_base-style navigation on the sonar costmap: a ``dict`` observation in, a command out.

    Args:
        platform: What it knows of the env it drives in: the sonar's range, the hull and the
            set-point limits (:meth:`Platform.of` the env's config).
        params: Every field of :class:`DWAParams` (:func:`shipped_params` reads them from
            ``configs/baselines/dwa.yaml``).
    """

    def __init__(self, platform: Platform, params: dict[str, Any]) -> None:
        self.platform = platform
        moved = sorted(set(params) & set(FROM_ENV))
        if moved:
            raise ValueError("dwa: " + ", ".join(f"{k} is the env's {FROM_ENV[k]}" for k in moved)
                             + ": set it in the env config the planner drives in, not in the planner's parameters")
        self.params = check_parameters(DWAParams, "dwa", params)
        #: Cells closer than this to the hull's axis touch it (move_base's inscribed radius).
        self.inscribed_radius = self.platform.hull_radius + self.params.footprint_padding
        self.oracle: Any = None
        self.reset()

    # -- episode state ------------------------------------------------------------------------------
    def reset(self, index: int = 0) -> None:
        self.costmap: SonarCostmap | None = None
        self.plan: np.ndarray = np.zeros((0, 2))
        self.plans: list[tuple[float, np.ndarray]] = []
        self._plan_version = -1
        self._plan_hidden = False  # the plan crosses shadowed cells: there was no way round them
        self._plan_time = -math.inf
        self._time = 0.0
        self._stuck = 0.0
        self._recovery = 0
        self._rotating = 0.0
        self._osc_flag = 0  # sign of yaw rate currently forbidden (0: none)
        self._osc_pose = np.zeros(2)
        self._progress_pose = np.full(2, np.nan)  # where the vehicle was when it last made progress
        self._progress_time = 0.0
        self._backing = 0.0  # metres still to back out
        self._backout_from = np.zeros(2)
        self.dead_ends: list[np.ndarray] = []  # where recoveries began, in the navigation frame
        p = self.params
        lim = self.platform
        self._drift = CurrentEstimator(1, lim.control_period, p.drift_time_constant, p.min_vel_theta)
        self.current = np.zeros(2)  # estimated world-frame current [m/s]
        self._slip = 0.0  # sway through the water now [m/s]
        self.velocity = (0.0, 0.0)  # surge over ground [m/s] and yaw rate [rad/s] the DVL and gyro read now
        #: How far the navigation estimate may have drifted since the start [m] (margin_per_metre per metre
        #: run, dropout_drift per second without bottom lock); a mark keeps the growth since it was made.
        self.uncertainty = 0.0
        self.gave_up = False

    def plan_history(self) -> list[tuple[float, np.ndarray]]:
        """Every global plan of the episode with the time it was made (for the figures)."""
        return self.plans

    def occupancy(self) -> tuple[np.ndarray, np.ndarray, float] | None:
        """The costmap (state grid, origin, resolution) as it ended (for the figures)."""
        if self.costmap is None:
            return None
        return self.costmap.state.copy(), self.costmap.origin.copy(), self.costmap.resolution

    # -- decision -----------------------------------------------------------------------------------
    def act(self, obs: dict[str, np.ndarray], index: int = 0) -> np.ndarray:
        """The command in [-1, 1]² for observation ``obs`` (``index``: the env, for the predictor interface)."""
        p = self.params
        lim = self.platform
        x, y, yaw = self._pose(obs)
        goal = obs["goal"][:2].astype(float)
        if p.window_from == "command":  # the last request, which COLA2's controller is tracking
            u, r = float(obs["nav"][8]) * lim.max_surge, float(obs["nav"][9]) * lim.max_yaw_rate
        else:  # DVL and gyro, as move_base's odometry
            u, r = float(obs["nav"][3]) * lim.max_surge, float(obs["nav"][5]) * lim.max_yaw_rate
        if self.costmap is None:
            self._start(obs["area"].astype(float), x, y)
        costmap = self.costmap
        assert costmap is not None
        sway = float(obs["nav"][4]) * lim.max_surge
        locked = float(obs["dvl_lock"][0]) > 0.5 if "dvl_lock" in obs else True
        run = math.hypot(float(obs["nav"][3]) * lim.max_surge, sway) * lim.control_period
        self.uncertainty += p.margin_per_metre * run + (0.0 if locked else p.dropout_drift * lim.control_period)
        if self.oracle is None:
            costmap.update(obs["beams"], lim.beam_width, p.shadow_depth, self.uncertainty, self._time)
            if p.mark_lifetime > 0:
                costmap.fade(self._time, p.mark_lifetime, p.persist_hits)
            costmap.clear_footprint((x, y), lim.hull_half_length)
        self.velocity = float(obs["nav"][3]) * lim.max_surge, float(obs["nav"][5]) * lim.max_yaw_rate
        self._estimate_current(yaw, sway, r)
        # What the current does not explain is the hull's own sideslip through the water (after a turn).
        self._slip = sway - (-math.sin(yaw) * self.current[0] + math.cos(yaw) * self.current[1])
        self._time += lim.control_period
        if self._needs_plan(x, y):
            self._replan(x, y, goal)
        command = self._recover(x, y, yaw, goal) if self._rotating > 0 or self._backing > 0 else None
        if command is None and self._no_progress(x, y):
            command = self._start_recovery(x, y, yaw, goal)
        if command is None:
            command = self._dwa(x, y, yaw, u, r, goal)
            if command is not None:
                self._stuck = 0.0
        if command is None:
            command = self._stuck_command(x, y, yaw, goal)
        v, w = command
        self._update_oscillation(x, y, v, w)
        return np.array([v / lim.max_surge if v >= 0 else -1.0, w / lim.max_yaw_rate])

    def _pose(self, obs: dict[str, np.ndarray]) -> tuple[float, float, float]:
        """The pose the stack navigates by: the navigation estimate, in whose frame the costmap is built."""
        x, y, yaw = (float(v) for v in obs["pose"])
        return x, y, yaw

    def _start(self, area: np.ndarray, x: float, y: float) -> None:
        p = self.params
        self.area = area
        self.costmap = SonarCostmap((0.0, 0.0), (float(area[0]), float(area[1])), p.resolution)
        self._progress_pose = np.array([x, y])
        if self.oracle is not None:
            self.oracle(self.costmap)

    def _estimate_current(self, yaw: float, sway: float, yaw_rate: float) -> None:
        """Update the current's estimate with the DVL's sway over ground at heading ``yaw``
        (:class:`~sparus_gym.sim.navigation.CurrentEstimator`, the one the ``costmap-drift`` mode observes)."""
        self._drift.update(np.array([yaw]), np.array([sway]), np.array([yaw_rate]))
        self.current = self._drift.current[0].copy()

    def _needs_plan(self, x: float, y: float) -> bool:
        if len(self.plan) == 0 or self._time - self._plan_time >= self.params.replan_period:
            return True
        if self.params.off_course_distance > 0 and \
                np.hypot(self.plan[:, 0] - x, self.plan[:, 1] - y).min() > self.params.off_course_distance:
            return True  # set off course (a gust of the current, a navigation jump): the plan starts elsewhere
        if self._plan_version == self.costmap.version:  # type: ignore[union-attr]
            return False
        return self._plan_blocked()

    def _plan_blocked(self) -> bool:
        """Whether the plan now crosses a cell the planner would not plan through (move_base replans
        when its path becomes invalid): one whose centre lies within the inscribed radius of a lethal
        cell, an unknown one within ``unknown_obstacle_distance`` of one, or a shadowed one. A wall
        marked across the plan, a bay's end wall among them, blocks it at once."""
        costmap = self.costmap
        assert costmap is not None
        p = self.params
        rows, cols, _ = costmap.cell(self.plan)  # the plan runs through cell centres
        if not self._plan_hidden and (costmap.state[rows[1:], cols[1:]] == SHADOW).any():
            return True
        unknown = costmap.state[rows, cols] == UNKNOWN
        far = np.inf if p.unknown == "forbidden" else p.unknown_obstacle_distance
        if p.unknown == "forbidden" and unknown[1:-1].any():
            return True
        lethal = costmap.state == LETHAL
        for radius, which in ((self.inscribed_radius, np.ones(len(rows), dtype=bool)), (far, unknown)):
            if not which.any() or not math.isfinite(radius):
                continue
            span = math.ceil(radius / costmap.resolution)
            di, dj = np.mgrid[-span : span + 1, -span : span + 1]
            near = (di**2 + dj**2) * costmap.resolution**2 <= radius**2
            padded = np.pad(lethal, span)
            r, c = rows[which][:, None] + span + di[near], cols[which][:, None] + span + dj[near]
            if padded[r, c].any():
                return True
        return False

    def _replan(self, x: float, y: float, goal: np.ndarray) -> None:
        p = self.params
        costmap = self.costmap
        assert costmap is not None
        distance = costmap.obstacle_distance()  # one distance transform serves the inflation and the unknown rule
        cost = costmap.inflated_cost(self.inscribed_radius, p.inflation_radius, p.cost_scaling_factor, distance)
        unknown_distance = np.inf if p.unknown == "forbidden" else p.unknown_obstacle_distance
        passable = plan_passable(distance, costmap.state == UNKNOWN, self.inscribed_radius, unknown_distance)
        hidden = costmap.state == SHADOW
        for place in self.dead_ends:
            rows, cols = costmap.disc(place, p.dead_end_radius)
            cost[rows, cols] = np.maximum(cost[rows, cols], _DEAD_END_COST)
        rows, cols, inside = costmap.cell(np.array([[x, y], goal]))
        self._plan_time, self._plan_version = self._time, costmap.version
        if not inside.all():
            self.plan = np.zeros((0, 2))
            return
        start, end = (int(rows[0]), int(cols[0])), (int(rows[1]), int(cols[1]))
        passable[start] = True  # the vehicle is where it is, whatever the map says
        if p.unknown == "forbidden":
            passable[end] = True
        # What may hide an obstacle blocks the plan while a way round it exists; where none does, the
        # plan crosses it at the highest passable cost rather than leave the vehicle without a plan.
        cells = grid_path(cost, start, end, passable & ~hidden)
        self._plan_hidden = len(cells) == 0 and bool(hidden.any())
        if self._plan_hidden:
            cost[hidden] = np.maximum(cost[hidden], _DEAD_END_COST)
            cells = grid_path(cost, start, end, passable)
        self.plan = costmap.centre(cells[:, 0], cells[:, 1]) if len(cells) else np.zeros((0, 2))
        self.plans.append((self._time, self.plan))

    def _dwa(self, x: float, y: float, yaw: float, u: float, r: float, goal: np.ndarray) -> tuple[float, float] | None:
        """The best admissible (surge, yaw rate) of the dynamic window, or None."""
        p = self.params
        lim = self.platform
        dt = lim.control_period
        # Samples spread evenly over the dynamic window, ends included (velocity_iterator.h).
        v = np.linspace(max(p.min_vel_x, u - p.acc_lim_x * dt), min(lim.max_surge, u + p.acc_lim_x * dt), p.vx_samples)
        w_lo, w_hi = r - p.acc_lim_theta * dt, r + p.acc_lim_theta * dt
        w = np.linspace(max(-lim.max_yaw_rate, w_lo), min(lim.max_yaw_rate, w_hi), p.vth_samples)
        vv, ww = (a.ravel() for a in np.meshgrid(v, w))
        keep = ~((np.abs(vv) < p.min_vel_trans) & (np.abs(ww) < p.min_vel_theta))
        if self._osc_flag:
            keep &= np.sign(ww) != self._osc_flag
        vv, ww = vv[keep], ww[keep]
        if len(vv) == 0:
            return None
        px, py, heading = self.rollout(x, y, yaw, vv, ww)
        clearance = self._clearance(px, py, heading, x, y)
        admissible = clearance.min(axis=1) > self.inscribed_radius
        if not admissible.any():
            return None
        # Obstacle critic: max inflation cost along the rollout.
        occ = np.where(clearance <= p.inflation_radius,
                       252 * np.exp(-p.cost_scaling_factor * (clearance - self.inscribed_radius)), 0.0).max(axis=1)
        end = np.stack([px[:, -1], py[:, -1]], axis=1)
        nose = end + p.forward_point_distance * np.stack([np.cos(heading[:, -1]), np.sin(heading[:, -1])], axis=1)
        local_goal, path = self._local_goal(x, y, goal)
        to_path, to_goal = self._distance_fields(x, y, local_goal, path)
        pd, gd = to_path(end), to_goal(end)
        admissible &= np.isfinite(pd) & np.isfinite(gd)  # the end cannot reach the plan: inside an obstacle
        if not admissible.any():
            return None
        # The nose may poke into an inflated cell the hull itself clears: count it at the end's distance.
        pd = pd + np.where(np.isfinite(nose_pd := to_path(nose)), nose_pd, pd + p.forward_point_distance)
        gd = gd + np.where(np.isfinite(nose_gd := to_goal(nose)), nose_gd, gd + p.forward_point_distance)
        score = p.path_distance_bias * pd + p.goal_distance_bias * gd + p.occdist_scale * occ
        score[~admissible] = np.inf
        best = int(np.argmin(score))
        return float(vv[best]), float(ww[best])

    def rollout(self, x: float, y: float, yaw: float, v: np.ndarray, w: np.ndarray, horizon: float | None = None,
                velocity: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Poses (x, y, heading), each ``(samples, steps)``, of requesting surge ``v`` and yaw rate ``w``
        for ``horizon`` (default ``sim_time``) seconds from ``(x, y, yaw)`` at ``velocity`` (surge, yaw
        rate; default: as measured at the last decision). The surge and the yaw rate near their
        set-points with first-order lags, as the Sparus II's controller brings them there; the surge is
        over ground along the heading; across it the estimated current's component plus the measured
        sideslip, decaying with the hull's sway time constant. Integrated at the middle of each
        ``sim_step``, the heading exactly."""
        p = self.params
        u0, r0 = self.velocity if velocity is None else velocity
        t = np.arange(1, round((horizon or p.sim_time) / p.sim_step) + 1) * p.sim_step
        mid_t = t - 0.5 * p.sim_step
        tau_u, tau_r = max(p.surge_time_constant, 1e-9), max(p.yaw_time_constant, 1e-9)
        surge = v[:, None] + (u0 - v[:, None]) * np.exp(-mid_t / tau_u)
        # The heading integrates r(t) = w + (r0 - w) exp(-t / tau) in closed form.
        mid = yaw + w[:, None] * mid_t + (r0 - w[:, None]) * tau_r * -np.expm1(-mid_t / tau_r)
        heading = yaw + w[:, None] * t + (r0 - w[:, None]) * tau_r * -np.expm1(-t / tau_r)
        c, s = np.cos(mid), np.sin(mid)
        slip = self._slip * np.exp(-mid_t / p.sway_time_constant)
        across = -s * self.current[0] + c * self.current[1] + slip  # velocity over ground to port
        px = x + np.cumsum((surge * c - across * s) * p.sim_step, axis=1)
        py = y + np.cumsum((surge * s + across * c) * p.sim_step, axis=1)
        return px, py, heading

    def _clearance(self, px: np.ndarray, py: np.ndarray, heading: np.ndarray, x: float, y: float) -> np.ndarray:
        """Distance from the hull axis (a segment) at each rollout pose to the nearest lethal cell or
        to the operating area's edge (leaving the area ends the mission like a collision)."""
        p = self.params
        lim = self.platform
        cos, sin = np.cos(heading), np.sin(heading)
        hx, hy = lim.hull_half_length * cos, lim.hull_half_length * sin
        # The distance to a straight edge is linear along the axis: one of its ends is nearest.
        ends_x, ends_y = np.stack([px + hx, px - hx]), np.stack([py + hy, py - hy])
        edge = np.minimum(np.minimum(ends_x, self.area[0] - ends_x), np.minimum(ends_y, self.area[1] - ends_y))
        edge = edge.min(axis=0) - p.area_margin
        costmap = self.costmap
        assert costmap is not None
        lethal = costmap.lethal_points()
        # A mark made earlier sits where the estimate then placed it: it keeps the drift grown since.
        margin = self.uncertainty - costmap.lethal_uncertainty()
        reach = max(lim.max_surge, lim.max_reverse) * p.sim_time + np.hypot(*self.current) * p.sim_time \
            + lim.hull_half_length + p.inflation_radius
        if len(lethal):
            near = np.hypot(lethal[:, 0] - x, lethal[:, 1] - y) <= reach + margin
            lethal, margin = lethal[near], margin[near]
        if len(lethal) == 0:
            return edge
        gap = _axis_gap(px, py, cos, sin, lethal, margin, lim.hull_half_length)
        return np.minimum(gap, edge)

    def _distance_fields(self, x: float, y: float, local_goal: np.ndarray, path: np.ndarray) -> tuple[Any, Any]:
        """base_local_planner's MapGrid: distances from the plan and from the local goal over the cells
        of the local window (``local_costmap_size`` square around the vehicle) that the hull can occupy,
        so the critics measure the way round a wall rather than through it. Returns two lookups from
        points (n, 2) to metres (inf outside the window or off the free cells)."""
        p = self.params
        costmap = self.costmap
        assert costmap is not None
        ny, nx = costmap.shape
        half = math.ceil(p.local_costmap_size / 2 / p.resolution)
        (row,), (col,), _ = costmap.cell(np.array([[x, y]]))
        r0, c0 = max(0, int(row) - half), max(0, int(col) - half)
        r1, c1 = min(ny, r0 + 2 * half), min(nx, c0 + 2 * half)
        # The hull clears a cell whose centre is beyond the inscribed radius of every lethal cell; lethal
        # cells just outside the window count too.
        pad = math.ceil(self.inscribed_radius / p.resolution) + 1
        q0, q1, k0, k1 = max(0, r0 - pad), min(ny, r1 + pad), max(0, c0 - pad), min(nx, c1 + pad)
        lethal = costmap.state[q0:q1, k0:k1] == LETHAL
        clear = ndimage.distance_transform_edt(~lethal) * p.resolution > self.inscribed_radius if lethal.any() \
            else np.ones(lethal.shape, dtype=bool)
        free = clear[r0 - q0 : r1 - q0, c0 - k0 : c1 - k0]
        if r0 <= row < r1 and c0 <= col < c1:
            free[row - r0, col - c0] = True  # the vehicle is where it is

        def nodes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            r, c, ok = costmap.cell(points)
            ok &= (r >= r0) & (r < r1) & (c >= c0) & (c < c1)
            index = np.where(ok, (r - r0) * (c1 - c0) + (c - c0), 0)
            return index, ok & free.ravel()[index]

        def field(sources: np.ndarray) -> Any:
            index, ok = nodes(sources)
            if not ok.any():  # the plan leaves the window at once: fall back to straight-line distances
                return lambda points: _nearest(points, sources)
            rows, cols = np.divmod(np.unique(index[ok]), c1 - c0)
            dist = distance_field(free, rows, cols, p.resolution).ravel()

            def lookup(points: np.ndarray) -> np.ndarray:
                index, ok = nodes(points)
                return np.where(ok, dist[index], np.inf)

            return lookup

        return field(path), field(local_goal[None, :])

    def _local_goal(self, x: float, y: float, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The plan point ``local_goal_distance`` ahead of the vehicle's nearest plan point, and the
        plan from that nearest point on."""
        if len(self.plan) == 0:
            return goal, goal[None, :]
        here = int(np.argmin(np.hypot(self.plan[:, 0] - x, self.plan[:, 1] - y)))
        rest = self.plan[here:]
        run = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(rest, axis=0).T))])
        ahead = int(np.searchsorted(run, self.params.local_goal_distance))
        return rest[min(ahead, len(rest) - 1)], rest[: ahead + 1]

    # -- when no command is admissible, or no progress is made ---------------------------------------
    def _no_progress(self, x: float, y: float) -> bool:
        """move_base's oscillation watchdog: true once the vehicle has not moved ``oscillation_distance``
        in ``oscillation_timeout`` seconds."""
        p = self.params
        if math.hypot(x - self._progress_pose[0], y - self._progress_pose[1]) > p.oscillation_distance:
            self._progress_pose, self._progress_time = np.array([x, y]), self._time
            self._recovery = 0  # as move_base: progress restarts the recovery sequence
            return False
        return self._time - self._progress_time >= p.oscillation_timeout

    def _stuck_command(self, x: float, y: float, yaw: float, goal: np.ndarray) -> tuple[float, float]:
        p = self.params
        lim = self.platform
        self._stuck += lim.control_period
        if self._stuck < p.controller_patience:  # wait for the next replan to find a way
            return self._hold_off(x, y, yaw)
        return self._start_recovery(x, y, yaw, goal)

    def _hold_off(self, x: float, y: float, yaw: float) -> tuple[float, float]:
        """Stop, as move_base does, if the hull stays clear while it waits; else the command, ahead or
        astern, whose rollout keeps the most clearance, if that rollout keeps the hull clear. With
        none, stop: the caller's patience then runs the recoveries.

        A robot on the ground stays where it stopped. The Sparus II's controller holds a zero surge over
        ground, but nothing holds its sway: a cross current carries it on, onto what made every command
        inadmissible.
        """
        p = self.params
        lim = self.platform
        if self._clear(x, y, yaw, 0.0, 0.0, p.controller_patience):
            return 0.0, 0.0
        v = np.concatenate([[-lim.max_reverse], np.linspace(0.0, lim.max_surge, p.vx_samples)])
        w = np.linspace(-lim.max_yaw_rate, lim.max_yaw_rate, p.vth_samples)
        vv, ww = (a.ravel() for a in np.meshgrid(v, w))
        command, clearance = self._clearest(x, y, yaw, vv, ww)
        return command if clearance > self.inscribed_radius else (0.0, 0.0)

    def _clearest(self, x: float, y: float, yaw: float, v: np.ndarray, w: np.ndarray, horizon: float | None = None
                  ) -> tuple[tuple[float, float], float]:
        """Of the commands (v, w), the one whose rollout keeps the most clearance, and that clearance."""
        px, py, heading = self.rollout(x, y, yaw, v, w, horizon)
        clearance = self._clearance(px, py, heading, x, y).min(axis=1)
        best = int(np.argmax(clearance))
        return (float(v[best]), float(w[best])), float(clearance[best])

    def _start_recovery(self, x: float, y: float, yaw: float, goal: np.ndarray) -> tuple[float, float]:
        """The next recovery behaviour; giving up when they are exhausted."""
        p = self.params
        self._stuck = 0.0
        if self._recovery >= len(_RECOVERIES):
            self.gave_up = True
            return 0.0, 0.0
        behaviour = _RECOVERIES[self._recovery]
        self._recovery += 1
        costmap = self.costmap
        assert costmap is not None
        if behaviour == "back_out":
            self.dead_ends.append(np.array([x, y]))
            self._backing, self._backout_from = p.backout_distance, np.array([x, y])
        elif behaviour.endswith("_reset"):
            if self.oracle is None:  # a true map has nothing stale to forget
                half = p.conservative_reset_dist if behaviour == "conservative_reset" else p.aggressive_reset_dist
                costmap.reset_outside((x, y), half)
        else:  # rotate in place, a full turn (the Sparus II can pivot, slowly)
            self._rotating = 2 * math.pi
        self.plan = np.zeros((0, 2))
        return self._recover(x, y, yaw, goal) or (0.0, 0.0)

    def _recover(self, x: float, y: float, yaw: float, goal: np.ndarray) -> tuple[float, float] | None:
        """The running recovery's command: backing out straight while the stern is clear, or turning
        in place towards the goal side until a full turn is done; None when it has ended."""
        p = self.params
        lim = self.platform
        if self._backing > 0:
            backed = math.hypot(x - self._backout_from[0], y - self._backout_from[1])
            if backed < self._backing and not self._can_turn(x, y, yaw):
                # Astern, steering the stern away from the walls: straight back from a crooked hull
                # would run it into the side of a narrow bay.
                rates = np.linspace(-lim.max_yaw_rate, lim.max_yaw_rate, p.vth_samples)
                command, clearance = self._clearest(x, y, yaw, np.full(len(rates), -lim.max_reverse), rates,
                                                    4 * lim.control_period)
                if clearance > self.inscribed_radius:
                    return command
            self._backing = 0.0
            self._recovered(x, y)
            return None
        self._rotating -= lim.max_yaw_rate * lim.control_period
        side = math.remainder(math.atan2(goal[1] - y, goal[0] - x) - yaw, math.tau)
        w = math.copysign(lim.max_yaw_rate, side if side != 0 else 1.0)
        # As RotateRecovery, stop turning where the turn would touch something.
        if self._rotating <= 0 or not self._clear(x, y, yaw, 0.0, w):
            self._rotating = 0.0
            self._recovered(x, y)
            return None
        return 0.0, w

    def _clear(self, x: float, y: float, yaw: float, v: float, w: float, horizon: float | None = None) -> bool:
        """Whether holding (v, w) for ``horizon`` (default ``sim_time``) keeps the hull beyond the
        inscribed radius."""
        px, py, heading = self.rollout(x, y, yaw, np.array([v]), np.array([w]), horizon)
        return bool(self._clearance(px, py, heading, x, y).min() > self.inscribed_radius)

    def _can_turn(self, x: float, y: float, yaw: float) -> bool:
        """Whether the hull can pivot here, one way or the other (a back-out goes on until it can)."""
        w = self.platform.max_yaw_rate
        return self._clear(x, y, yaw, 0.0, w) or self._clear(x, y, yaw, 0.0, -w)

    def _recovered(self, x: float, y: float) -> None:
        """A recovery has ended: progress is counted from here (its own motion is not progress)."""
        self._progress_pose, self._progress_time = np.array([x, y]), self._time

    def _update_oscillation(self, x: float, y: float, v: float, w: float) -> None:
        """Forbid flipping the turn direction while nearly stopped, until the vehicle has moved."""
        p = self.params
        if self._osc_flag and math.hypot(x - self._osc_pose[0], y - self._osc_pose[1]) > p.oscillation_reset_dist:
            self._osc_flag = 0
        if abs(v) <= p.min_vel_trans and abs(w) >= p.min_vel_theta:
            self._osc_flag = -int(np.sign(w))  # forbid the opposite turn direction
            self._osc_pose = np.array([x, y])


@njit(cache=True)
def _axis_gap(px, py, cos, sin, points, margins, half_length):  # pragma: no cover - compiled
    """Distance from the hull axis (the segment of ``half_length`` either side of each pose, along its
    heading) to the nearest of ``points``, each moved ``margins`` nearer, per pose: one pass over the
    points, where numpy's broadcast would hold every (pose, point) pair."""
    gap = np.full(px.shape, np.inf)
    for i in range(px.shape[0]):
        for j in range(px.shape[1]):
            c, s, best = cos[i, j], sin[i, j], np.inf
            for k in range(len(points)):
                dx, dy = points[k, 0] - px[i, j], points[k, 1] - py[i, j]
                along = min(max(dx * c + dy * s, -half_length), half_length)
                best = min(best, math.hypot(dx - along * c, dy - along * s) - margins[k])
            gap[i, j] = best
    return gap


def _nearest(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance from each point to the nearest point of ``path``."""
    d2 = ((points[:, None, :] - path[None, :, :]) ** 2).sum(axis=2)
    return np.sqrt(d2.min(axis=1))


