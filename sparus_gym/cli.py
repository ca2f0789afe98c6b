"""The ``sparus-gym`` command line: one console script with subcommands.

``sparus-gym rollout`` runs one episode per map with a scripted policy, prints the outcomes and writes
an animated GIF and the last frame of each episode, with the resolved env config beside them.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from .config import ConfigError, config_to_dict, load_config, make_config
from .metrics import classify

__all__ = ["main"]


def rollout(
    map_spec: str, policy_name: str, seed: int, env_config: dict[str, Any], out: Path | None, frame_every: int
) -> dict[str, Any]:
    """Run one episode of ``policy_name`` on ``map_spec``; write its GIF and last frame to ``out``."""
    from .baselines import make_baseline

    env = gym.make("SparusMSIS-v0", render_mode="rgb_array" if out else None, config=env_config, map=map_spec)
    policy = make_baseline(policy_name)
    obs, info = env.reset(seed=seed)
    frames: list[np.ndarray] = [env.render()] if out else []  # type: ignore[list-item]
    path, prev = 0.0, info["pose"]
    min_clearance, total_reward, steps = info["clearance"], 0.0, 0
    terminated = truncated = False
    while not (terminated or truncated):
        action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        total_reward += float(reward)
        path += math.dist(prev[:2], info["pose"][:2])
        prev = info["pose"]
        min_clearance = min(min_clearance, info["clearance"])
        if out and (steps % frame_every == 0 or terminated or truncated):
            frames.append(env.render())  # type: ignore[arg-type]
    record = {
        "map": info["map_name"],
        "policy": policy_name,
        "seed": seed,
        "outcome": classify(info, truncated),
        "steps": steps,
        "time_s": round(info["time"], 2),
        "path_m": round(path, 2),
        "min_clearance_m": round(min_clearance, 3),
        "reward": round(total_reward, 3),
    }
    if out:
        record["gif"], record["png"] = _write_pictures(frames, out / f"rollout-{info['map_name']}-{policy_name}")
    env.close()
    return record


def _write_pictures(frames: list[np.ndarray], stem: Path) -> tuple[str, str]:
    try:
        from PIL import Image
    except ImportError as exc:  # pillow comes with the render extra
        raise SystemExit('writing pictures needs pillow: pip install "sparus-gym[render]"') from exc
    images = [Image.fromarray(f).resize((f.shape[1] // 2, f.shape[0] // 2)) for f in frames]
    gif, png = stem.with_suffix(".gif"), stem.with_suffix(".png")
    images[0].save(gif, save_all=True, append_images=images[1:], duration=100, loop=0, optimize=True)
    Image.fromarray(frames[-1]).save(png)
    return str(gif), str(png)


def _print_table(rows: list[dict[str, Any]], columns: Sequence[str]) -> None:
    widths = [max(len(c), *(len(str(r[c])) for r in rows)) for c in columns]
    print("  ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True)))
    for r in rows:
        print("  ".join(str(r[c]).ljust(w) for c, w in zip(columns, widths, strict=True)))


def _env_config(path: str | None) -> dict[str, Any]:
    return config_to_dict(load_config(path)) if path else {}


def cmd_rollout(args: argparse.Namespace) -> int:
    """Run and record one episode per map."""
    env_config = _env_config(args.env_config)
    out = Path(args.out) if args.out else None
    if out:
        out.mkdir(parents=True, exist_ok=True)
    rows = [rollout(m, args.policy, args.seed, env_config, out, args.frame_every) for m in args.map]
    _print_table(rows, ["map", "policy", "outcome", "steps", "time_s", "path_m", "min_clearance_m", "reward"])
    if out:
        resolved = config_to_dict(make_config(env_config))
        (out / "rollout.json").write_text(json.dumps({"command": sys.argv, "episodes": rows}, indent=2))
        (out / "env-config.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))
        for r in rows:
            print(f"wrote {r['gif']} and {r['png']}")
    return 0


def _progress(results: Any, total: int) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm comes with the train extra; without it, no bar
        return results
    return tqdm(results, total=total, unit="episode", leave=False)


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Evaluate policies on suites and maps; write results.json, episodes.csv and figures."""
    from .evaluation import Target, evaluate, summarize

    env_config = _env_config(args.env_config)
    targets = [Target("suite", s) for s in args.suite or []] + [Target("map", m) for m in args.map or []]
    if not targets:
        raise ValueError("give at least one --suite or --map")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summaries, episodes = [], []
    for policy in args.policy:
        for target in targets:
            results = evaluate(policy, target, args.episodes, args.seed, env_config, args.workers,
                               trace_episodes=set(range(args.plot)), progress=_progress)
            summaries.append(summarize(results))
            episodes.extend(results)
    _print_table(
        [_rounded(s) for s in summaries],
        ["policy", "suite", "episodes", "success_rate", "collision_rate", "timeout_rate", "spl",
         "mean_path_length", "mean_min_clearance", "decision_ms_median"],
    )
    resolved = config_to_dict(make_config(env_config))
    (out / "results.json").write_text(
        json.dumps({"command": sys.argv, "env_config": resolved, "results": summaries}, indent=2)
    )
    rows = [e.row() for e in episodes]
    with open(out / "episodes.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / "env-config.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))
    from .plots import plot_episode, plot_rates

    plot_rates(summaries, out / "rates.png")
    for e in episodes:
        if e.trace is not None:
            plot_episode(e, out / f"episode-{e.policy}-{Path(e.target).stem}-{e.episode}.png")
    print(f"wrote {out / 'results.json'}, {out / 'episodes.csv'} and figures in {out}")
    return 0


def _rounded(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: round(v, 3) if isinstance(v, float) else v for k, v in summary.items()}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``sparus-gym``."""
    from .baselines import BASELINES

    parser = argparse.ArgumentParser(prog="sparus-gym", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("rollout", help="run one episode per map with a scripted policy and record it")
    p.add_argument("--map", action="append", help="map: shipped name, YAML path, 'rocks' or 'columns' (repeatable;"
                   " default: the thesis's stone-field and breakwater)")
    p.add_argument("--policy", default="reactive", choices=sorted(BASELINES), help="scripted policy")
    p.add_argument("--seed", type=int, default=0, help="episode seed (default: 0)")
    p.add_argument("--env-config", help="YAML file of env config overrides")
    p.add_argument("--out", default="results", help="folder for GIFs, pictures and JSON ('' to skip; default: results)")
    p.add_argument("--frame-every", type=int, default=8, help="record every N-th step in the GIF (default: 8)")
    p.set_defaults(func=cmd_rollout)

    e = sub.add_parser("evaluate", help="evaluate policies on suites and maps")
    e.add_argument("--policy", action="append", required=True, help="baseline name (repeatable)")
    e.add_argument("--suite", action="append", help="shipped suite (rocks-eval, columns-eval) or suite YAML")
    e.add_argument("--map", action="append", help="map YAML path or shipped map name (repeatable)")
    e.add_argument("--episodes", type=int, default=100, help="episodes per (policy, suite or map) (default: 100)")
    e.add_argument("--seed", type=int, default=0, help="episode i is reset with seed + i (default: 0)")
    e.add_argument("--workers", type=int, default=1, help="parallel processes (default: 1)")
    e.add_argument("--env-config", help="YAML file (or shipped name) of env config overrides")
    e.add_argument("--plot", type=int, default=0, help="draw figures of the first N episodes (default: 0)")
    e.add_argument("--out", default="results", help="output folder (default: results)")
    e.set_defaults(func=cmd_evaluate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sparus-gym`` console script."""
    args = build_parser().parse_args(argv)
    if args.command == "rollout" and args.map is None:
        args.map = ["stone-field", "breakwater"]
    try:
        return int(args.func(args))
    except (ConfigError, ValueError, FileNotFoundError) as exc:
        print(f"sparus-gym: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
