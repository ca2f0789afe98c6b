"""The ``sparus-gym`` command line (also ``python -m sparus_gym``): one console script with subcommands.

``sparus-gym evaluate`` runs policies on suites and maps, prints the summary table and writes
results.json, episodes.csv, the resolved env config, figures and, with ``--record``, GIFs.
``sparus-gym train`` trains from a YAML config or resumes a run; ``sparus-gym tune`` runs a sweep of
training runs on Ray Tune; ``sparus-gym list`` says what ships. Exit status: see :data:`EPILOG`.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

__all__ = ["BACKEND_NAMES", "BASELINE_NAMES", "EPILOG", "LIST_KINDS", "OBS_MODE_NAMES", "main"]

# What the parser offers, written out: importing the modules that define them would cost --help and
# --version seconds (numpy, scipy, numba, torch). A test checks them against those modules.
#: The scripted baselines (``sparus_gym.baselines.BASELINES``).
BASELINE_NAMES = ("dwa", "dwa-oracle", "apf", "vfh", "bug2", "reactive", "straight", "random")
#: Evaluation backends (``sparus_gym.evaluation.episodes.BACKENDS``).
BACKEND_NAMES = ("local", "ray")
#: Observation modes (``sparus_gym.config.OBS_MODES``).
OBS_MODE_NAMES = ("sectors", "image", "dict", "costmap", "costmap-drift", "sectors-route", "sectors-route-arcs")
#: What ``list`` lists (``sparus_gym.evaluation.listing.KINDS``).
LIST_KINDS = ("baselines", "agents", "maps", "suites", "env-configs", "training-configs", "sweeps")

#: What ``--help`` says after the subcommands, in plain text.
EPILOG = ("exit status: 0 done; 1 an error, named in one line (a bad file, config or value; a training run "
          "stopped by an env fault; show: a map the hull cannot cross); 2 a usage error (unknown option, missing "
          "argument, a count out of range); 130 interrupted (Ctrl-C, or SIGTERM while training)")


def _print_table(rows: list[dict[str, Any]], columns: Sequence[str]) -> None:
    widths = [max(len(c), *(len(str(r[c])) for r in rows)) for c in columns]
    print("  ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True)))
    for r in rows:
        print("  ".join(str(r[c]).ljust(w) for c, w in zip(columns, widths, strict=True)))


def _env_config(path: str | None) -> dict[str, Any]:
    from sparus_gym.config import config_to_dict, load_config

    return config_to_dict(load_config(path)) if path else {}


def _progress(label: str) -> Callable[[Iterator[Any], int], Iterator[Any]]:
    """How evaluate shows ``label``'s episodes coming in: a bar on a terminal, a line now and then in a log
    (which would get every redraw of the bar)."""
    from sparus_gym.ticker import Ticker, on_terminal

    def lines(results: Iterator[Any], total: int) -> Iterator[Any]:
        ticker = Ticker(label, total, "episodes")
        for done, result in enumerate(results, 1):
            ticker.update(done)
            yield result

    def bar(results: Iterator[Any], total: int) -> Iterator[Any]:
        try:
            from tqdm import tqdm
        except ImportError:  # tqdm comes with the train extra; without it, lines
            return lines(results, total)
        return iter(tqdm(results, total=total, unit="episode", desc=label, leave=False))

    return bar if on_terminal() else lines


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Evaluate policies on suites and maps; write results.json, episodes.csv and figures."""
    from sparus_gym.evaluation.episodes import Target, env_mismatch, evaluate, summarize, summarize_benchmark
    from sparus_gym.evaluation.metrics import OUTCOMES
    from sparus_gym.maps import load_benchmark

    env_config = _env_config(args.env_config)
    # A benchmark given as --suite stands for its suites; its policies' means come after the table.
    benchmarks = [(spec, load_benchmark(spec)) for spec in args.suite or []]
    suites = [name for spec, b in benchmarks for name in (b.suites if b else [spec])]
    targets = [Target("suite", s) for s in dict.fromkeys(suites)] + [Target("map", m) for m in args.map or []]
    from sparus_gym.agents import agent_names
    from sparus_gym.baselines import BASELINES

    for spec in args.policy:
        if spec not in BASELINES and spec not in agent_names() and spec.endswith(".zip") and Path(spec).is_file():
            print(f"sparus-gym: warning: {spec} is a pickle: loading it runs code from whoever wrote it; "
                  "load only model files you trust (shipped agents are checked against their SHA-256)",
                  file=sys.stderr)
    # A model scored on another env than its own is a fair test of it, but it must be the user's choice.
    warnings = [w for w in (env_mismatch(spec, env_config) for spec in dict.fromkeys(args.policy)) if w]
    for w in warnings:
        print(f"sparus-gym: warning: {w}", file=sys.stderr)
    if args.compare and (len(args.policy) < 2 or not args.plot):
        raise ValueError("--compare draws the episodes --plot N traces of two or more --policy: give both")
    if args.record:
        from sparus_gym.envs.video import Recorder

        Recorder()  # fails here, with the install hint, rather than in a worker
    out = Path(args.out)
    earlier = _earlier_files(out)
    if earlier and not args.overwrite:
        shown = ", ".join(p.name for p in earlier[:4]) + (", ..." if len(earlier) > 4 else "")
        raise ValueError(f"{out} holds the files of an earlier evaluate ({shown}): give --overwrite to replace "
                         "them, or another --out")
    for file in earlier:  # before the episodes: GIFs are recorded into the folder as they run
        file.unlink()
    out.mkdir(parents=True, exist_ok=True)
    summaries: list[dict[str, Any]] = []
    episodes: list[Any] = []
    for policy in args.policy:
        for target in targets:
            results = evaluate(policy, target, args.episodes, args.seed, env_config, args.workers,
                               trace_episodes=set(range(args.plot)), record_episodes=set(range(args.record)),
                               record_dir=out, progress=_progress(f"evaluate {policy} {_short(target.name)}"),
                               vecnormalize=False if args.no_vecnormalize else args.vecnormalize,
                               backend=args.backend, address=args.address)
            summaries.append(summarize(results) | _suite_version(target))
            episodes.extend(results)
    _print_table(
        [_rounded(s) | {"suite": _short(s["suite"])} for s in summaries],
        ["policy", "suite", "episodes", *(f"{o}_rate" for o in OUTCOMES), "spl", "mean_path_length",
         "mean_min_clearance", "decision_ms_median"],
    )
    overall = [
        summarize_benchmark(b.name, [s for s in summaries if s["policy"] == policy and s["suite"] in b.suites])
        for _, b in benchmarks if b for policy in args.policy
    ]
    if overall:
        print()
        _print_table([_rounded(o) | {"suites": len(o["suites"])} for o in overall],
                     ["policy", "benchmark", "suites", "success_rate", "collision_rate", "spl"])
    import yaml

    from sparus_gym.config import config_to_dict, make_config

    config = make_config(env_config)
    resolved = config_to_dict(config)
    rows = [e.row() for e in episodes]
    with open(out / "episodes.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / "env-config.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False))
    figures = _figures(args, out, summaries, episodes, config.vehicle.hull_radius)
    videos = [Path(e.video) for e in episodes if e.video]
    files = sorted({p.name for p in [out / "episodes.csv", out / "env-config.yaml", *figures, *videos]
                    if p.parent.resolve() == out.resolve()})
    # Last, with the list of what this run wrote: what a later --overwrite removes.
    (out / "results.json").write_text(json.dumps(
        {"command": sys.argv, "version": _version(), "env_config": resolved, "warnings": warnings, "results": summaries,
         "benchmarks": overall, "files": files}, indent=2))
    print(f"wrote {out / 'results.json'}, {out / 'episodes.csv'} and figures in {out}")
    return 0


#: The files evaluate writes into its --out folder, as it names them: what an earlier run left there
#: when its results.json lists none (a run that stopped before writing it).
_EVALUATE_FILES = ("results.json", "episodes.csv", "env-config.yaml", "rates.png", "episode-*.png", "episode-*.gif",
                   "compare-*.png", "compare-*.gif")


def _earlier_files(out: Path) -> list[Path]:
    """The files an earlier ``evaluate`` wrote in folder ``out``: those its results.json lists, or else
    those named as evaluate names them."""
    if not out.is_dir():
        return []
    try:
        listed = json.loads((out / "results.json").read_text())["files"]
    except (OSError, ValueError, KeyError, TypeError):
        listed = None
    if isinstance(listed, list) and all(isinstance(n, str) for n in listed):
        # Plain names only: a results.json cannot point the removal outside the folder.
        files = [out / n for n in [*listed, "results.json"] if n == Path(n).name and n not in ("", "..")]
    else:
        files = [p for pattern in _EVALUATE_FILES for p in out.glob(pattern)]
    return sorted({f for f in files if f.is_file()})


def _figures(args: argparse.Namespace, out: Path, summaries: list[dict[str, Any]], episodes: list[Any],
             hull_radius: float) -> list[Path]:
    """rates.png, the traced episodes' figures and, with --compare, the policies side by side: the files
    written."""
    from sparus_gym.envs.video import side_by_side
    from sparus_gym.evaluation.plots import plot_comparison, plot_episode, plot_rates

    written = [out / "rates.png"]
    plot_rates(summaries, written[0])
    for e in episodes:
        if e.trace is not None:
            written.append(out / f"{e.stem}.png")
            plot_episode(e, written[-1], hull_radius)
        if e.video:
            print(f"recorded {e.video}")
    if not args.compare:
        return written
    for name in dict.fromkeys(e.target for e in episodes):
        for i in range(args.plot):
            same = [e for e in episodes if e.target == name and e.episode == i and e.trace is not None]
            written.append(out / f"compare-{Path(name).stem}-{i}.png")
            plot_comparison(same, written[-1], hull_radius)
        for i in range(args.record):
            gifs = [Path(e.video) for e in episodes if e.target == name and e.episode == i and e.video]
            if len(gifs) > 1:
                written.append(Path(side_by_side(gifs, out / f"compare-{Path(name).stem}-{i}.gif")))
                print(f"recorded {written[-1]}")
    return written


def cmd_train(args: argparse.Namespace) -> int:
    """Train an agent from a config, or continue an interrupted run."""
    from sparus_gym.training.config import TrainingError, load_train_config, parse_assignments
    from sparus_gym.training.run import resume, train

    if args.resume:
        given = (args.config, args.env_kwargs, args.hyperparams, args.eval, args.total_timesteps, args.n_envs,
                 args.seed)
        if any(v is not None for v in given):
            raise TrainingError("--resume continues a run with its saved config; give no other options")
        return resume(Path(args.resume))
    if not args.config:
        raise TrainingError("give --config (a YAML file or shipped name) or --resume RUN_FOLDER")
    cfg = load_train_config(
        args.config,
        {"eval": parse_assignments(args.eval, "--eval")} if args.eval else None,
        env_kwargs=parse_assignments(args.env_kwargs or [], "--env-kwargs"),
        hyperparams=parse_assignments(args.hyperparams or [], "--hyperparams"),
        total_timesteps=args.total_timesteps,
        n_envs=args.n_envs,
        seed=args.seed,
    )
    run = Path(args.out) / (args.name or f"{cfg.algo}-{Path(args.config).stem}-{cfg.seed}")
    if run.exists():
        raise TrainingError(f"{run} exists: continue it with --resume {run}, or choose another --name or --out")
    print(f"training {cfg.algo} into {run}")
    return train(cfg, run)


def cmd_tune(args: argparse.Namespace) -> int:
    """Run a Ray Tune sweep of training runs from a search-space file."""
    from sparus_gym.training.sweeps import run_sweep

    folder = run_sweep(args.config, Path(args.out), args.address, args.name)
    print(f"wrote {folder / 'results.csv'}, {folder / 'best-config.yaml'} and {folder / 'validation.png'}; "
          f"trial run folders in {folder / 'runs'}")
    return 0


def cmd_play(args: argparse.Namespace) -> int:
    """Drive the vehicle with the keyboard in the env's window."""
    from sparus_gym.envs.play import play

    env_kwargs: dict[str, Any] = {"config": _env_config(args.env_config)}
    if args.map:
        env_kwargs["map"] = args.map
    if args.obs_mode:
        env_kwargs["obs_mode"] = args.obs_mode
    outcomes = play(env_kwargs, args.seed, Path(args.record) if args.record else None)
    for k, o in enumerate(outcomes):
        what = "success" if o["is_success"] else "collision" if o["collision"] else (
            "out of bounds" if o["out_of_bounds"] else "timeout")
        print(f"episode {k}: {what} after {o['time']:.0f} s")
    if args.record:
        print(f"recorded {args.record}")
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    """Draw a map file, a shipped map or the first maps of a suite, optionally with one sonar sweep."""
    import math

    from sparus_gym.envs.sparus_msis import SparusMSISEnv
    from sparus_gym.evaluation.episodes import Target, _reset_options
    from sparus_gym.evaluation.plots import plot_map
    from sparus_gym.maps import load_benchmark, load_suite, resolve_map
    from sparus_gym.ticker import Ticker, on_terminal

    env_config = _env_config(args.env_config)
    is_suite = _is_suite(args.target)
    if is_suite and load_benchmark(args.target) is not None:
        raise ValueError(f"{args.target} is a benchmark of several suites: show one of them")
    if is_suite and args.maps > len(suite := load_suite(args.target)):
        raise ValueError(f"suite {suite.name} has {len(suite)} maps; --maps {args.maps} asks for more")
    target = Target("suite", args.target) if is_suite else Target("map", args.target, resolve_map(args.target))
    out = Path(args.out) if args.out else Path(f"{Path(args.target).stem}.png")
    count = args.maps if is_suite else 1
    env = SparusMSISEnv(config=env_config, obs_mode="dict", **target.env_kwargs())
    hull_radius = env.config.vehicle.hull_radius
    blocked = 0
    ticker = None if on_terminal() or not is_suite else Ticker(f"show {_short(args.target)}", count, "maps")
    for k in range(count):
        env.reset(seed=k, options=_reset_options(target, k))
        world_map = env.map
        assert world_map is not None
        file = out if count == 1 else out.with_name(f"{out.stem}-{k}{out.suffix or '.png'}")
        length = plot_map(world_map, file, hull_radius, _one_sweep(env) if args.sonar else None)
        verdict = (f"feasible: shortest path {length:.1f} m" if math.isfinite(length) else
                   f"NOT feasible: no route from start to goal clears the hull (radius {hull_radius:g} m)")
        blocked += not math.isfinite(length)
        print(f"{world_map.name}: {verdict}; wrote {file}")
        if ticker is not None:
            ticker.update(k + 1)
    env.close()
    return 1 if blocked else 0


def _is_suite(spec: str) -> bool:
    """Whether ``spec`` names a suite (shipped, or a suite file: a family and seeds, or a list of maps)
    rather than a map."""
    from sparus_gym.checks import yaml_mapping
    from sparus_gym.resources import shipped_names

    if spec in shipped_names("suites"):
        return True
    path = Path(spec)
    if path.suffix not in (".yaml", ".yml") or not path.is_file():
        return False
    keys = set(yaml_mapping(path.read_text(), spec, ValueError, empty=True))
    return {"family", "seeds"} <= keys or "maps" in keys


def _one_sweep(env: Any) -> dict[str, Any]:
    """The sonar's beams and detections over one sweep of the head, the vehicle holding still at the start."""
    import math

    import numpy as np

    sonar = env.config.sonar
    steps = math.ceil(len(sonar.head_positions) * sonar.ping_period / env.config.control_period)
    beams = []
    for _ in range(steps):
        obs, *_ = env.step(np.zeros(2, dtype=np.float32))
        beams.append(obs["beams"][obs["beams"][:, 4] > 0, :4])
    count = int(obs["detections_count"][0])
    rel, (x, y, yaw) = obs["detections"][:count, :2], obs["pose"]
    c, s = math.cos(yaw), math.sin(yaw)
    detections = np.column_stack([x + c * rel[:, 0] - s * rel[:, 1], y + s * rel[:, 0] + c * rel[:, 1]])
    return {"beams": np.concatenate(beams), "detections": detections}


def cmd_list(args: argparse.Namespace) -> int:
    """Print what ships, one line each."""
    from sparus_gym.evaluation.listing import shipped

    for heading, items in shipped(args.kinds or None):
        print(f"{heading}:")
        width = max((len(name) for name, _ in items), default=0)
        for name, description in items:
            print(f"  {name.ljust(width)}  {description}".rstrip())
    return 0


def _version() -> str:
    from sparus_gym import __version__

    return __version__


def _suite_version(target: Any) -> dict[str, int]:
    """The version of a suite target's maps, which its scores hold for (nothing for a map)."""
    from sparus_gym.maps import load_suite

    return {"suite_version": load_suite(target.name).version} if target.kind == "suite" else {}


def _short(target: str) -> str:
    """A suite or map file as its figures name it (the file's stem); shipped names as they are."""
    return Path(target).stem if target.endswith((".yaml", ".yml")) else target


def _rounded(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: round(v, 3) if isinstance(v, float) else v for k, v in summary.items()}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``sparus-gym``."""

    from sparus_gym import __version__

    parser = argparse.ArgumentParser(
        prog="sparus-gym", epilog=EPILOG,
        description="SparusMSIS-v0: sonar-based obstacle avoidance for the Sparus II AUV. Evaluate policies, train "
                    "and tune agents, list what ships.")
    parser.add_argument("--version", action="version", version=f"sparus-gym {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    e = sub.add_parser("evaluate", help="evaluate policies on suites and maps")
    e.add_argument("--policy", action="append", required=True,
                   help=f"baseline ({', '.join(BASELINE_NAMES)}), shipped agent or model .zip (repeatable)")
    e.add_argument("--suite", action="append",
                   help="shipped suite (<family>-eval, <family>-val, or benchmark: every eval suite) or suite YAML")
    e.add_argument("--map", action="append", help="map YAML path or shipped map name (repeatable)")
    e.add_argument("--episodes", type=_count(1), default=100, help="episodes per (policy, suite or map) (default: 100)")
    e.add_argument("--seed", type=_count(0), default=0, help="episode i is reset with seed + i (default: 0)")
    e.add_argument("--workers", type=_count(1), default=1, help="parallel processes of the local backend (default: 1)")
    e.add_argument("--backend", choices=BACKEND_NAMES, default="local",
                   help="local: this process or --workers processes; ray: Ray tasks, on a local Ray with this "
                        "machine's CPUs or the cluster at --address (default: local)")
    e.add_argument("--address", help="Ray cluster to run on with --backend ray (auto, HOST:PORT or ray://HOST:10001)")
    e.add_argument("--env-config", help="YAML file (or shipped name) of env config overrides")
    e.add_argument("--plot", type=_count(0), default=0, help="draw figures of the first N episodes (default: 0)")
    e.add_argument("--compare", action="store_true",
                   help="also draw the policies' trajectories of each of those episodes on one map (compare-*.png) "
                        "and, with --record, their GIFs side by side (compare-*.gif)")
    stats = e.add_mutually_exclusive_group()
    stats.add_argument("--vecnormalize", metavar="PATH",
                       help="VecNormalize statistics of the model zips given (default: found beside each model, "
                            "X_vecnormalize.pkl or rl_zoo3's */vecnormalize.pkl; none found is an error)")
    stats.add_argument("--no-vecnormalize", action="store_true",
                       help="the model zips were trained without VecNormalize: score them without statistics")
    e.add_argument("--record", type=_count(1), nargs="?", const=1, default=0, metavar="N",
                   help="write a GIF of the first N episodes of each policy and target (--record alone: 1)")
    e.add_argument("--out", default="results", help="output folder (default: results)")
    e.add_argument("--overwrite", action="store_true",
                   help="replace the files of an earlier evaluate in --out (those its results.json lists, and "
                        "nothing else); without it such a folder is refused")
    e.set_defaults(func=cmd_evaluate, usage_error=e.error)

    t = sub.add_parser("train", help="train an agent from a YAML config (rl-zoo style), or resume a run",
                       description="Overrides apply in this order: the config file, then --env-kwargs and "
                       "--hyperparams, then --eval, --total-timesteps, --n-envs and --seed. Values are YAML data "
                       "(2e6 and 3e-4 are numbers); dotted keys reach nested mappings (sonar.range=30).")
    t.add_argument("--config", help="training config: YAML path or shipped name (configs/ppo/: mixed, rocks, ...)")
    t.add_argument("--resume", metavar="RUN", help="continue the run in this folder from its latest checkpoint")
    t.add_argument("--env-kwargs", nargs="+", metavar="KEY=VALUE", help="env keyword overrides")
    t.add_argument("--hyperparams", nargs="+", metavar="KEY=VALUE", help="algorithm hyperparameter overrides")
    t.add_argument("--eval", nargs="+", metavar="KEY=VALUE",
                   help="validation overrides: suites=[rocks-val], episodes=10, freq=50000")
    t.add_argument("--total-timesteps", type=_count(1), help="env steps to train for, e.g. 2e6")
    t.add_argument("--n-envs", type=_count(1), help="parallel envs")
    t.add_argument("--seed", type=_count(0), help="seed of the run (default: the config's)")
    t.add_argument("--out", default="runs", help="folder for run folders (default: runs)")
    t.add_argument("--name", help="run folder name (default: ALGO-CONFIG-SEED)")
    t.set_defaults(func=cmd_train)

    u = sub.add_parser("tune", help="a Ray Tune sweep of training runs (pip install \"sparus-gym[ray]\")",
                       description="Each trial is a `sparus-gym train` run in SWEEP/runs/<trial>, resumable with "
                       "--resume; the sweep writes results.csv, best-config.yaml and validation.png.")
    u.add_argument("--config", required=True, help="search-space file: YAML path or shipped name (configs/tune/)")
    u.add_argument("--address", help="Ray cluster to run on (default: a local Ray with this machine's CPUs)")
    u.add_argument("--out", default="sweeps", help="folder for sweep folders (default: sweeps)")
    u.add_argument("--name", help="sweep folder name (default: the search-space file's name)")
    u.set_defaults(func=cmd_tune)

    pl = sub.add_parser("play", help="drive the Sparus II with the keyboard in the env's window",
                        description="Up/down: surge set-point +/- 0.25; left/right (held): turn to port/starboard; "
                        "space: pause; r: new episode; q or esc: quit. The window is render_mode='human'.")
    pl.add_argument("--map", help="map family, shipped map name or map YAML (default: a family drawn per episode)")
    pl.add_argument("--env-config", help="YAML file (or shipped name) of env config overrides")
    pl.add_argument("--obs-mode", choices=OBS_MODE_NAMES,
                    help="observation mode (the picture is the same)")
    pl.add_argument("--seed", type=_count(0), help="seed of the first episode")
    pl.add_argument("--record", metavar="OUT.gif", help="write the drive as a GIF")
    pl.set_defaults(func=cmd_play)

    sh = sub.add_parser("show", help="draw a map or the first maps of a suite, and whether the hull can pass",
                        description="Collidable obstacles filled, low ones (below the keel) hatched; start, goal, "
                        "current and the hull's shortest path. Prints whether the hull can reach the goal; exits "
                        "1 when it cannot on a map drawn (its PNG is still written). A malformed map file prints "
                        "what is wrong with it.")
    sh.add_argument("target", metavar="MAP|SUITE", help="map YAML path, shipped map name or shipped suite name")
    sh.add_argument("--out", help="PNG file (default: NAME.png here; a suite's maps get -0, -1... suffixes)")
    sh.add_argument("--maps", type=_count(1), default=3, help="how many of a suite's first maps to draw (default: 3)")
    sh.add_argument("--sonar", action="store_true", help="overlay one full sweep of the sonar from the start pose")
    sh.add_argument("--env-config", help="YAML file (or shipped name) of env config overrides (sonar, vehicle...)")
    sh.set_defaults(func=cmd_show)

    ls = sub.add_parser("list", help="what ships: baselines, agents, maps, suites, configs",
                        description="One line per shipped item, with a short description (agents: their success "
                        "rates on the test suites of their model cards).")
    ls.add_argument("kinds", nargs="*", metavar="KIND", help=f"any of {', '.join(LIST_KINDS)} (default: all)")
    ls.set_defaults(func=cmd_list)
    return parser


def _count(minimum: int) -> Callable[[str], int]:
    """The argparse type of a whole number >= ``minimum``, which may be written 2e6: out of range is a
    usage error naming the option, before anything runs."""

    def parse(text: str) -> int:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not value.is_integer():
            raise argparse.ArgumentTypeError(f"not a whole number: {text!r}")
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be {minimum} or more, got {text}")
        return int(value)

    return parse


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sparus-gym`` console script."""
    args = build_parser().parse_args(argv)
    if args.command == "evaluate" and not (args.suite or args.map):
        args.usage_error("give at least one --suite or --map")
    try:
        return int(args.func(args))
    except (ValueError, FileNotFoundError, ImportError) as exc:  # a ConfigError is a ValueError
        print(f"sparus-gym: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # the shell's status for a command stopped by Ctrl-C
        print("sparus-gym: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
