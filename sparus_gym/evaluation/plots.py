"""Figures in the manner of the thesis's chapter 5: the map with the sonar-built occupancy grid, the
planner's path and the driven trajectory (its Figs. 5.1 and 5.5), x(t) and y(t) of planned versus
driven (Figs. 5.2–5.3 and 5.6–5.7), a comparison of the policies' outcome rates, and their robustness
curves against the severity of the conditions."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from sparus_gym.evaluation.episodes import EpisodeResult
from sparus_gym.evaluation.metrics import OUTCOMES
from sparus_gym.maps import HULL_RADIUS, Circle, Map

__all__ = ["plot_comparison", "plot_episode", "plot_map", "plot_rates", "plot_robustness", "plot_validation"]


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _plot_map(ax: Any, world_map: Map, hull_radius: float) -> None:
    from matplotlib.patches import Circle as Disc
    from matplotlib.patches import Polygon as Poly

    for o in world_map.obstacles:
        solid = world_map.collidable(o, hull_radius)
        style = {"facecolor": "#b59a72" if solid else "none", "edgecolor": "#6b5a42" if solid else "#5a8fb0",
                 "hatch": None if solid else "////", "linewidth": 0.8, "zorder": 3}
        if isinstance(o, Circle):
            ax.add_patch(Disc((o.x, o.y), o.radius, **style))
        else:
            for part in o.parts:
                ax.add_patch(Poly(part, closed=True, **style))
    g = world_map.goal
    ax.add_patch(Disc((g.x, g.y), g.radius, fill=False, edgecolor="#1f9d55", linewidth=1.5, zorder=4))
    ax.plot([world_map.start.x], [world_map.start.y], "o", color="#1f9d55", zorder=4)
    ax.set_xlim(0, world_map.size[0])
    ax.set_ylim(0, world_map.size[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


#: How an episode's end is marked: matplotlib marker and colour per outcome.
_END_MARKS = {"success": ("o", "#2e7d32"), "collision": ("X", "#c62828"), "out_of_bounds": ("X", "#6a1b9a"),
              "timeout": ("s", "#f9a825"), "aborted": ("s", "#757575")}


def _mark_end(ax: Any, pose: Any, outcome: str, colour: str | None = None) -> None:
    """Mark where an episode ended (a cross where it collided), filled in the outcome's colour."""
    marker, fill = _END_MARKS[outcome]
    ax.plot([pose[0]], [pose[1]], marker=marker, ms=10, mfc=fill, mec=colour or "black", mew=1.2, ls="none",
            zorder=9, label=f"end: {outcome.replace('_', ' ')}" if colour is None else None)


def plot_comparison(results: list[EpisodeResult], path: Path, hull_radius: float = HULL_RADIUS) -> None:
    """The traced trajectories of several policies in the same episode (same map, same seed) on one
    map, each end marked by its outcome."""
    plt = _pyplot()
    traced = [r for r in results if r.trace is not None]
    if len({(r.target, r.episode) for r in traced}) != 1 or len(traced) < 2:
        raise ValueError("a comparison needs two or more traced results of the same episode")
    world_map: Map = traced[0].trace["map"]  # type: ignore[index]
    w, h = world_map.size
    fig, ax = plt.subplots(figsize=(min(14.0, 3.0 + w / 8), min(10.0, 1.5 + h / 8)), constrained_layout=True)
    _plot_map(ax, world_map, hull_radius)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, r in enumerate(traced):
        pose = np.asarray(r.trace["pose"])  # type: ignore[index]
        colour = colours[k % len(colours)]
        how = f"{r.outcome.replace('_', ' ')}, {r.path_length:.0f} m, {r.time_s:.0f} s"
        ax.plot(pose[:, 0], pose[:, 1], color=colour, lw=1.6, zorder=7, label=f"{_policy_label(r.policy)}: {how}")
        _mark_end(ax, pose[-1], r.outcome, colour)
    ax.set_title(f"{world_map.name}, episode {traced[0].episode} (seed {traced[0].seed})", fontsize=10)
    ax.legend(loc="lower right", fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _planned_along(trace: dict[str, Any]) -> np.ndarray | None:
    """For each traced time, the point of the then-current global plan nearest the vehicle."""
    plans = trace.get("plan")
    if not plans:
        return None
    times = np.array([t for t, _ in plans])
    pose = np.asarray(trace["pose"])[:, :2]
    out = np.full((len(trace["t"]), 2), np.nan)
    for i, t in enumerate(trace["t"]):
        k = int(np.searchsorted(times, t, side="right")) - 1
        if k < 0 or len(plans[k][1]) == 0:
            continue
        plan = plans[k][1]
        out[i] = plan[int(np.argmin(np.hypot(*(plan - pose[i]).T)))]
    return out


def plot_episode(result: EpisodeResult, path: Path, hull_radius: float = HULL_RADIUS) -> None:
    """Map, occupancy grid, plan and trajectory of one traced episode, and its x(t), y(t).

    ``hull_radius`` [m], the episode's vehicle's, decides which obstacles are drawn as collidable.
    """
    plt = _pyplot()
    trace = result.trace
    if trace is None:
        raise ValueError("the episode was not traced: evaluate it with trace_episodes")
    world_map: Map = trace["map"]
    pose = np.asarray(trace["pose"])
    est = np.asarray(trace["pose_est"])
    t = np.asarray(trace["t"])
    planned = _planned_along(trace)
    fig = plt.figure(figsize=(12, 8.5), constrained_layout=True)
    grid = fig.add_gridspec(3, 2, height_ratios=[2.2, 1, 1])
    ax = fig.add_subplot(grid[0, :])
    occupancy = trace.get("occupancy")
    if occupancy is not None:
        state, origin, res = occupancy
        extent = (origin[0], origin[0] + state.shape[1] * res, origin[1], origin[1] + state.shape[0] * res)
        shade = np.where(state == 2, 0.0, np.where(state == 0, 1.0, 0.82))  # lethal, free, unknown
        ax.imshow(shade, origin="lower", extent=extent, cmap="gray", vmin=0, vmax=1, zorder=1,
                  interpolation="nearest")
    _plot_map(ax, world_map, hull_radius)
    if occupancy is None and trace.get("sensed"):  # what a policy without a map of its own had to go on
        sensed = np.concatenate(trace["sensed"])
        ax.plot(sensed[:, 0], sensed[:, 1], ".", color="#c62828", ms=1.5, alpha=0.5, zorder=4,
                label="detections (navigation frame)")
    if trace.get("plan"):
        for _, plan in trace["plan"][:-1]:
            if len(plan):
                ax.plot(plan[:, 0], plan[:, 1], color="#e0a100", alpha=0.15, linewidth=0.8, zorder=5)
        last = trace["plan"][-1][1]
        if len(last):
            ax.plot(last[:, 0], last[:, 1], "--", color="#e08e00", linewidth=1.4, label="last global plan", zorder=6)
    ax.plot(pose[:, 0], pose[:, 1], color="#1565c0", linewidth=1.6, label="driven (true)", zorder=7)
    ax.plot(est[:, 0], est[:, 1], ":", color="#c62828", linewidth=1.2, label="navigation estimate", zorder=7)
    _mark_end(ax, pose[-1], result.outcome)
    ax.set_title(f"{result.policy} on {result.map_name} (seed {result.seed}): {result.outcome}, "
                 f"{result.path_length:.1f} m in {result.time_s:.0f} s")
    ax.legend(loc="upper left", fontsize=8)
    for k, (name, column) in enumerate((("x", 0), ("y", 1))):
        sub = fig.add_subplot(grid[1 + k, :])
        sub.plot(t, pose[:, column], color="#1565c0", label="driven (true)")
        sub.plot(t, est[:, column], ":", color="#c62828", label="navigation estimate")
        if planned is not None:
            sub.plot(t, planned[:, column], "--", color="#e08e00", label="planned (nearest plan point)")
        sub.set_ylabel(f"{name} [m]")
        sub.grid(alpha=0.3)
        if k == 1:
            sub.set_xlabel("t [s]")
        sub.legend(loc="best", fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _policy_label(policy: str) -> str:
    """A model zip as its run folder and file (two runs' best_model.zip differ), others as named."""
    if not policy.endswith(".zip"):
        return policy
    path = Path(policy)
    return f"{path.parent.name}/{path.stem}" if path.parent.name else path.stem


def plot_rates(summaries: list[dict[str, Any]], path: Path) -> None:
    """One panel per suite or map: each policy's episodes split by outcome (stacked to 1), with the
    95 % Wilson interval of the success rate."""
    plt = _pyplot()
    colours = {"success": "#2e7d32", "collision": "#c62828", "out_of_bounds": "#6a1b9a", "timeout": "#f9a825",
               "aborted": "#757575"}
    suites = list(dict.fromkeys(s["suite"] for s in summaries))
    policies = list(dict.fromkeys(s["policy"] for s in summaries))
    fig, axes = plt.subplots(1, len(suites), figsize=(max(6.0, 0.9 * len(policies) + 1.5) * len(suites), 4.2),
                             constrained_layout=True, squeeze=False, sharey=True)
    for ax, suite in zip(axes[0], suites, strict=True):
        rows = [s for s in summaries if s["suite"] == suite]
        x = np.arange(len(rows))
        bottom = np.zeros(len(rows))
        for outcome in OUTCOMES:
            rate = np.array([r[f"{outcome}_rate"] for r in rows])
            ax.bar(x, rate, 0.7, bottom=bottom, color=colours[outcome], label=outcome.replace("_", " "))
            bottom += rate
        success = np.array([r["success_rate"] for r in rows])
        ci = np.array([r["success_rate_ci95"] for r in rows])
        err = np.maximum(np.stack([success - ci[:, 0], ci[:, 1] - success]), 0.0)  # rounding can cross it
        ax.errorbar(x, success, yerr=err, fmt="none", ecolor="black", capsize=3, lw=1)
        ax.set_xticks(x, [_policy_label(r["policy"]) for r in rows],
                      fontsize=8, rotation=30, ha="right")
        ax.set_title(Path(suite).stem, fontsize=10)
        ax.set_ylim(0, 1.02)
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].set_ylabel("share of episodes (success: 95 % Wilson interval)")
    axes[0][-1].legend(fontsize=8, loc="lower right", framealpha=0.9)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_robustness(points: list[dict[str, Any]], factors: list[str], path: Path,
                    mce: dict[str, float] | None = None) -> None:
    """One panel per condition factor: each policy's success rate (solid) and collision rate (dashed)
    against the severity level, from the robustness evaluation's curve ``points`` (policy, factor, level,
    rates; the level-0 points, factor ``none``, start every panel); ``mce`` (policy → mCE) labels the lines."""
    plt = _pyplot()
    panels = factors or ["none"]
    policies = list(dict.fromkeys(p["policy"] for p in points))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels) + 0.6, 3.6), constrained_layout=True,
                             squeeze=False, sharey=True)
    for ax, factor in zip(axes[0], panels, strict=True):
        for k, policy in enumerate(policies):
            line = sorted((p for p in points if p["policy"] == policy and p["factor"] in (factor, "none")),
                          key=lambda p: p["level"])
            if not line:
                continue
            levels = [p["level"] for p in line]
            label = _policy_label(policy)
            if mce and policy in mce:
                value = mce[policy]
                shown = f"{value:.2f}" if np.isfinite(value) else "inf" if value > 0 else "undefined"
                label += f" (mCE {shown})"
            colour = colours[k % len(colours)]
            ax.plot(levels, [p["success_rate"] for p in line], "o-", color=colour, lw=1.5, ms=4, label=label)
            ax.plot(levels, [p["collision_rate"] for p in line], "x--", color=colour, lw=1, ms=4)
        ax.set_title(factor if factor != "none" else "level 0 only", fontsize=10)
        ax.set_xlabel("severity level")
        ax.set_xticks(range(6))
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success (solid) and collision (dashed) rate")
    axes[0][-1].legend(fontsize=7, loc="best", framealpha=0.9)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_validation(curves: dict[str, Path], path: Path, reference: dict[str, dict[str, float]] | None = None) -> None:
    """Validation success rates against training steps: one panel per suite of the ``evaluations.csv``
    files in ``curves`` (label → file) and one for all suites together; ``reference`` (label → suite →
    rate, e.g. a baseline's rates on the same validation maps) as dashed lines."""
    import csv

    plt = _pyplot()
    runs = {}
    for label, file in curves.items():
        with open(file) as f:
            runs[label] = list(csv.DictReader(f))
    columns = list(dict.fromkeys(k for rows in runs.values() for k in (rows[0] if rows else {})
                                 if k.endswith("_success_rate")))
    columns = [c for c in columns if c != "success_rate"] + ["success_rate"]
    fig, axes = plt.subplots(1, len(columns), figsize=(3.0 * len(columns), 3.2), constrained_layout=True,
                             squeeze=False, sharey=True)
    for ax, column in zip(axes[0], columns, strict=True):
        suite = column.removesuffix("_success_rate") if column != "success_rate" else "all"
        for label, rows in runs.items():
            points = [(int(r["timesteps"]), float(r[column])) for r in rows if r.get(column) not in (None, "")]
            if points:
                steps, rates = zip(*points, strict=True)
                ax.plot(np.array(steps) / 1e6, rates, marker=".", lw=1.2, label=label)
        for name, baseline in (reference or {}).items():
            if suite in baseline:
                ax.axhline(baseline[suite], ls="--", lw=1, color="black", alpha=0.6, label=name)
        ax.set_title(suite, fontsize=10)
        ax.set_xlabel("env steps [M]")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("validation success rate")
    axes[0][-1].legend(fontsize=7, loc="lower right", framealpha=0.9)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_map(world_map: Map, path: Path, hull_radius: float = HULL_RADIUS, sweep: dict[str, np.ndarray] | None = None
             ) -> float:
    """A map as the env will meet it: collidable obstacles filled, low ones (below the keel) hatched,
    start and goal, the current, and the hull's shortest path (or that there is none). ``sweep``
    (``beams``: (n, 4) sonar x, y, bearing, free range; ``detections``: (m, 2) x, y) overlays one
    sweep of the sonar. Returns the length of that path [m] (inf: the hull cannot reach the goal)."""
    from sparus_gym.maps import shortest_path, shortest_path_length

    plt = _pyplot()
    w, h = world_map.size
    fig, ax = plt.subplots(figsize=(min(14.0, 3.0 + w / 8), min(10.0, 1.5 + h / 8)), constrained_layout=True)
    _plot_map(ax, world_map, hull_radius)
    length = shortest_path_length(world_map, clearance=hull_radius, hull_radius=hull_radius)
    if np.isfinite(length):
        route = shortest_path(world_map, clearance=hull_radius, hull_radius=hull_radius)
        ax.plot(route[:, 0], route[:, 1], "--", color="#e08e00", lw=1.3, label=f"shortest path for the hull "
                f"({length:.0f} m)", zorder=5)
    if world_map.current is not None and world_map.current.speed > 0:
        c = world_map.current
        ax.annotate("", xy=(0.08 * w + 0.06 * w * np.cos(c.direction), 0.92 * h + 0.06 * w * np.sin(c.direction)),
                    xytext=(0.08 * w, 0.92 * h), arrowprops={"arrowstyle": "->", "color": "#1565c0", "lw": 2})
        ax.text(0.08 * w, 0.92 * h - 0.05 * h, f"current {c.speed:.2f} m/s", color="#1565c0", fontsize=8, ha="center")
    if sweep is not None:
        beams = sweep["beams"]
        ends = beams[:, :2] + beams[:, 3:4] * np.column_stack([np.cos(beams[:, 2]), np.sin(beams[:, 2])])
        for (x, y), (ex, ey) in zip(beams[:, :2], ends, strict=True):
            ax.plot([x, ex], [y, ey], color="#90caf9", lw=0.5, alpha=0.6, zorder=2)
        if len(sweep["detections"]):
            ax.plot(*sweep["detections"].T, ".", color="#c62828", ms=3, label="detections of one sweep", zorder=6)
    feasible = "feasible" if np.isfinite(length) else "NOT feasible: no path clears the hull"
    ax.set_title(f"{world_map.name}: {len(world_map.obstacles)} obstacles, {feasible}", fontsize=10)
    if ax.get_legend_handles_labels()[0]:  # an unpassable map without a sweep has nothing to label
        ax.legend(loc="lower right", fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return float(length)
