"""The thesis's navigation stack as move_base runs it: sonar costmap, global Dijkstra plan, DWA, recoveries.

Data flow per decision: the ``dict`` observation's beams update the costmap (clear along each beam,
mark its detection); the global planner (Dijkstra, navfn costs) replans when the map changed under
the plan or every ``replan_period``; the Dynamic Window Approach samples (surge, yaw-rate) pairs
reachable within one control period under the vehicle's acceleration limits, rolls each out at
constant velocity for ``sim_time``, rejects rollouts whose hull comes within the inscribed radius
of a lethal cell, and scores the rest with move_base's critics (path distance, goal distance,
obstacle cost, in metres) plus oscillation suppression. With no admissible command it stops, then
runs move_base's recoveries (conservative costmap reset, rotate in place, aggressive reset, rotate)
and gives up honestly when they are exhausted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .base import ScriptedPolicy, parameters
from .costmap import LETHAL, UNKNOWN, SonarCostmap
from .planner import grid_path

__all__ = ["DWAOraclePolicy", "DWAParams", "DWAPolicy"]


@dataclass(frozen=True)
class DWAParams:
    """Parameters of the stack; move_base names where they exist. Values: ``configs/baselines/dwa.yaml``."""

    resolution: float  # costmap cell [m]
    margin: float  # costmap extends this far beyond the start–goal box [m]
    hull_half_length: float  # half the distance between the hull's end-cap centres [m]
    inscribed_radius: float  # hull radius 0.115 + padding 0.185 (covers the cell rounding) [m]
    inflation_radius: float  # [m]
    cost_scaling_factor: float  # Nav2's k in 252 exp(-k (d - r_inscribed))
    unknown: str  # "free" (track_unknown_space false) or "forbidden" (only discovered cells)
    max_vel_x: float  # [m/s] (the env's full-ahead set-point)
    min_vel_x: float  # no reversing, as move_base's default
    max_vel_theta: float  # [rad/s] (the env's full yaw set-point)
    acc_lim_x: float  # surge acceleration the Sparus II reaches within a control period [m/s²]
    acc_lim_theta: float  # [rad/s²]
    min_vel_trans: float  # no "creep" sample slower than this unless it turns
    min_vel_theta: float  # [rad/s]
    control_period: float  # the env's agent period: the dynamic window spans this [s]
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
    replan_period: float  # [s]
    oscillation_reset_dist: float  # [m]
    controller_patience: float  # stuck this long before a recovery [s]
    conservative_reset_dist: float  # [m]
    aggressive_reset_dist: float  # [m]
    sonar_range: float  # [m]

    def __post_init__(self) -> None:
        if self.window_from not in ("measured", "command"):
            raise ValueError(f"dwa.window_from must be 'measured' or 'command', got {self.window_from!r}")
        if self.unknown not in ("free", "forbidden"):
            raise ValueError(f"dwa.unknown must be 'free' or 'forbidden', got {self.unknown!r}")


_RECOVERIES = ("conservative_reset", "rotate", "aggressive_reset", "rotate")


class DWAPolicy(ScriptedPolicy):
    """move_base-style navigation on the sonar costmap (``dict`` observations).

    Args:
        params: Every field of :class:`DWAParams` (``make_baseline("dwa")`` reads them from
            ``configs/baselines/dwa.yaml``).
    """

    obs_mode = "dict"

    def __init__(self, **params: Any) -> None:
        self.params = parameters(DWAParams, "dwa", params)
        p = self.params
        self._n_steps = max(1, round(p.sim_time / p.sim_step))
        self.oracle: Any = None
        self.reset()

    # -- episode state ------------------------------------------------------------------------------
    def reset(self, index: int = 0) -> None:
        self.costmap: SonarCostmap | None = None
        self.plan: np.ndarray = np.zeros((0, 2))
        self.plans: list[tuple[float, np.ndarray]] = []
        self._plan_version = -1
        self._plan_time = -math.inf
        self._time = 0.0
        self._stuck = 0.0
        self._recovery = 0
        self._rotating = 0.0
        self._osc_flag = 0  # sign of yaw rate currently forbidden (0: none)
        self._osc_pose = np.zeros(2)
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
    def act(self, obs: dict[str, np.ndarray], index: int) -> np.ndarray:
        p = self.params
        x, y, yaw = (float(v) for v in obs["pose"])
        goal = obs["goal"][:2].astype(float)
        if p.window_from == "command":  # the last request, which COLA2's controller is tracking
            u, r = float(obs["nav"][8]) * p.max_vel_x, float(obs["nav"][9]) * p.max_vel_theta
        else:  # DVL and gyro, as move_base's odometry
            u, r = float(obs["nav"][3]) * p.max_vel_x, float(obs["nav"][5]) * p.max_vel_theta
        if self.costmap is None:
            self._start(np.array([x, y]), goal)
        costmap = self.costmap
        assert costmap is not None
        if self.oracle is None:
            costmap.update(obs["beams"], p.sonar_range)
            costmap.clear_footprint((x, y), p.hull_half_length)
        self._time += p.control_period
        if self._needs_plan(x, y):
            self._replan(x, y, goal)
        command = self._recover(x, y, yaw, goal) if self._rotating > 0 else None
        if command is None:
            command = self._dwa(x, y, yaw, u, r, goal)
        if command is None:
            command = self._stuck_command(x, y, yaw, goal)
        else:
            self._stuck = 0.0
        v, w = command
        self._update_oscillation(x, y, v, w)
        return np.array([v / p.max_vel_x if v >= 0 else -1.0, w / p.max_vel_theta])

    def _start(self, xy: np.ndarray, goal: np.ndarray) -> None:
        p = self.params
        lower = np.minimum(xy, goal) - p.margin
        upper = np.maximum(xy, goal) + p.margin
        self.costmap = SonarCostmap((lower[0], lower[1]), (upper[0], upper[1]), p.resolution)
        if self.oracle is not None:
            self.oracle(self.costmap)

    def _needs_plan(self, x: float, y: float) -> bool:
        if len(self.plan) == 0 or self._time - self._plan_time >= self.params.replan_period:
            return True
        if self._plan_version == self.costmap.version:  # type: ignore[union-attr]
            return False
        return bool(self._blocked(self.plan).any())

    def _blocked(self, points: np.ndarray) -> np.ndarray:
        """Whether each point lies within the inscribed radius of a lethal cell."""
        costmap = self.costmap
        assert costmap is not None
        lethal = costmap.lethal_points()
        if len(lethal) == 0 or len(points) == 0:
            return np.zeros(len(points), dtype=bool)
        d2 = ((points[:, None, :] - lethal[None, :, :]) ** 2).sum(axis=2)
        return d2.min(axis=1) < self.params.inscribed_radius**2

    def _replan(self, x: float, y: float, goal: np.ndarray) -> None:
        p = self.params
        costmap = self.costmap
        assert costmap is not None
        cost = costmap.inflated_cost(p.inscribed_radius, p.inflation_radius, p.cost_scaling_factor)
        passable = cost < 253
        if p.unknown == "forbidden":
            passable &= costmap.state != UNKNOWN
        rows, cols, inside = costmap.cell(np.array([[x, y], goal]))
        self._plan_time, self._plan_version = self._time, costmap.version
        if not inside.all():
            self.plan = np.zeros((0, 2))
            return
        start, end = (int(rows[0]), int(cols[0])), (int(rows[1]), int(cols[1]))
        passable[start] = True  # the vehicle is where it is, whatever the map says
        if p.unknown == "forbidden":
            passable[end] = True
        cells = grid_path(cost, start, end, passable)
        self.plan = costmap.centre(cells[:, 0], cells[:, 1]) if len(cells) else np.zeros((0, 2))
        self.plans.append((self._time, self.plan))

    def _dwa(self, x: float, y: float, yaw: float, u: float, r: float, goal: np.ndarray) -> tuple[float, float] | None:
        """The best admissible (surge, yaw rate) of the dynamic window, or None."""
        p = self.params
        dt = p.control_period
        # Samples spread evenly over the dynamic window, ends included (velocity_iterator.h).
        v = np.linspace(max(p.min_vel_x, u - p.acc_lim_x * dt), min(p.max_vel_x, u + p.acc_lim_x * dt), p.vx_samples)
        w_lo, w_hi = r - p.acc_lim_theta * dt, r + p.acc_lim_theta * dt
        w = np.linspace(max(-p.max_vel_theta, w_lo), min(p.max_vel_theta, w_hi), p.vth_samples)
        vv, ww = (a.ravel() for a in np.meshgrid(v, w))
        keep = ~((np.abs(vv) < p.min_vel_trans) & (np.abs(ww) < p.min_vel_theta))
        if self._osc_flag:
            keep &= np.sign(ww) != self._osc_flag
        vv, ww = vv[keep], ww[keep]
        if len(vv) == 0:
            return None
        # Constant-velocity unicycle rollouts, all samples at once: (samples, steps).
        t = (np.arange(1, self._n_steps + 1) * p.sim_step)[None, :]
        heading = yaw + ww[:, None] * t
        straight = np.abs(ww) < 1e-6
        safe_w = np.where(straight, 1.0, ww)[:, None]
        px = np.where(straight[:, None], x + vv[:, None] * t * np.cos(yaw),
                      x + vv[:, None] / safe_w * (np.sin(heading) - np.sin(yaw)))
        py = np.where(straight[:, None], y + vv[:, None] * t * np.sin(yaw),
                      y - vv[:, None] / safe_w * (np.cos(heading) - np.cos(yaw)))
        clearance = self._clearance(px, py, heading, x, y)
        admissible = clearance.min(axis=1) > p.inscribed_radius
        if not admissible.any():
            return None
        # Obstacle critic: max inflation cost along the rollout.
        occ = np.where(clearance <= p.inflation_radius,
                       252 * np.exp(-p.cost_scaling_factor * (clearance - p.inscribed_radius)), 0.0).max(axis=1)
        end = np.stack([px[:, -1], py[:, -1]], axis=1)
        nose = end + p.forward_point_distance * np.stack([np.cos(heading[:, -1]), np.sin(heading[:, -1])], axis=1)
        local_goal, path = self._local_goal(x, y, goal)
        pd = _nearest(end, path) + _nearest(nose, path)
        gd = np.hypot(*(end - local_goal).T) + np.hypot(*(nose - local_goal).T)
        score = p.path_distance_bias * pd + p.goal_distance_bias * gd + p.occdist_scale * occ
        score[~admissible] = np.inf
        best = int(np.argmin(score))
        self._recovery = 0
        return float(vv[best]), float(ww[best])

    def _clearance(self, px: np.ndarray, py: np.ndarray, heading: np.ndarray, x: float, y: float) -> np.ndarray:
        """Distance from the hull axis (a segment) at each rollout pose to the nearest lethal cell."""
        p = self.params
        lethal = self.costmap.lethal_points()  # type: ignore[union-attr]
        reach = p.max_vel_x * p.sim_time + p.hull_half_length + p.inflation_radius
        if len(lethal):
            lethal = lethal[np.hypot(lethal[:, 0] - x, lethal[:, 1] - y) <= reach]
        if len(lethal) == 0:
            return np.full(px.shape, np.inf)
        cx, cy = np.cos(heading)[..., None], np.sin(heading)[..., None]
        dx, dy = lethal[:, 0] - px[..., None], lethal[:, 1] - py[..., None]  # (samples, steps, points)
        along = np.clip(dx * cx + dy * cy, -p.hull_half_length, p.hull_half_length)
        gap = np.hypot(dx - along * cx, dy - along * cy)
        return gap.min(axis=2)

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

    # -- when no command is admissible ------------------------------------------------------------
    def _stuck_command(self, x: float, y: float, yaw: float, goal: np.ndarray) -> tuple[float, float]:
        p = self.params
        self._stuck += p.control_period
        if self._stuck < p.controller_patience:
            return 0.0, 0.0  # stop and let the next replan try again
        self._stuck = 0.0
        if self._recovery >= len(_RECOVERIES):
            self.gave_up = True
            return 0.0, 0.0
        behaviour = _RECOVERIES[self._recovery]
        self._recovery += 1
        costmap = self.costmap
        assert costmap is not None
        if behaviour == "conservative_reset":
            costmap.reset_outside((x, y), p.conservative_reset_dist)
        elif behaviour == "aggressive_reset":
            costmap.reset_outside((x, y), p.aggressive_reset_dist)
        else:  # rotate in place, a full turn (the Sparus II can pivot, slowly)
            self._rotating = 2 * math.pi
        self.plan = np.zeros((0, 2))
        return self._recover(x, y, yaw, goal) or (0.0, 0.0)

    def _recover(self, x: float, y: float, yaw: float, goal: np.ndarray) -> tuple[float, float] | None:
        """While rotating in place: keep turning towards the goal side until a full turn is done."""
        p = self.params
        self._rotating -= p.max_vel_theta * p.control_period
        if self._rotating <= 0:
            self._rotating = 0.0
            return None
        side = math.remainder(math.atan2(goal[1] - y, goal[0] - x) - yaw, math.tau)
        return 0.0, math.copysign(p.max_vel_theta, side if side != 0 else 1.0)

    def _update_oscillation(self, x: float, y: float, v: float, w: float) -> None:
        """Forbid flipping the turn direction while nearly stopped, until the vehicle has moved."""
        p = self.params
        if self._osc_flag and math.hypot(x - self._osc_pose[0], y - self._osc_pose[1]) > p.oscillation_reset_dist:
            self._osc_flag = 0
        if abs(v) <= p.min_vel_trans and abs(w) >= p.min_vel_theta:
            self._osc_flag = -int(np.sign(w))  # forbid the opposite turn direction
            self._osc_pose = np.array([x, y])


def _nearest(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance from each point to the nearest point of ``path``."""
    d2 = ((points[:, None, :] - path[None, :, :]) ** 2).sum(axis=2)
    return np.sqrt(d2.min(axis=1))


class DWAOraclePolicy(DWAPolicy):
    """The same stack on the true map: the costmap holds the collidable obstacles, no sonar.

    The one baseline that reads the true map, as an upper bound showing what sensing by sonar costs;
    the evaluation hands it the map through :meth:`use_true_map` at each reset.
    """

    def use_true_map(self, world_map: Any, hull_radius: float) -> None:
        """Take the episode's true map (called by the evaluation before the first step)."""
        self.oracle = _oracle_loader(world_map, hull_radius)


def _oracle_loader(world_map: Any, hull_radius: float) -> Any:
    """A hook that fills a costmap with the true map's collidable obstacles."""
    from sparus_gym.maps import rasterize

    def fill(costmap: SonarCostmap) -> None:
        grid = rasterize(world_map, costmap.resolution, hull_radius=hull_radius)
        rows, cols = np.nonzero(grid)
        xy = (np.stack([cols, rows], axis=1) + 0.5) * costmap.resolution
        r, c, inside = costmap.cell(xy)
        costmap.state[:] = 0
        costmap.state[r[inside], c[inside]] = LETHAL
        costmap.version += 1

    return fill
