"""The ``sparus-gym`` command line (also ``python -m sparus_gym``): one console script with subcommands.

``sparus-gym evaluate`` runs policies on suites and maps, prints the summary table and writes
results.json, episodes.csv, the resolved env config, figures and, with ``--record``, GIFs; with
``--suite robustness`` or ``--conditions`` it runs them under the condition presets, level by level, and
reports each policy's curves and corruption errors.
``sparus-gym train`` trains from a YAML config or resumes a run; ``sparus-gym tune`` runs a sweep of
training runs on Ray Tune; ``sparus-gym list`` says what ships. Exit status: see :data:`EPILOG`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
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


def _env_config(path: str | None) -> dict[str, Any]:
    from sparus_gym.config import config_to_dict, load_config

    return config_to_dict(load_config(path)) if path else {}


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Evaluate policies on suites and maps; write results.json, episodes.csv and figures."""
    from sparus_gym.evaluation.report import Request, run

    run(Request(
        policies=args.policy, suites=args.suite or [], maps=args.map or [], episodes=args.episodes, seed=args.seed,
        env_config=_env_config(args.env_config), workers=args.workers, plot=args.plot, record=args.record,
        compare=args.compare, out=Path(args.out), overwrite=args.overwrite,
        vecnormalize=False if args.no_vecnormalize else args.vecnormalize, backend=args.backend,
        address=args.address, command=sys.argv,
        conditions=args.conditions.split(",") if args.conditions is not None else None, levels=args.levels,
        resume=args.resume,
    ))
    return 0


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
    from sparus_gym.evaluation.show import show

    blocked = show(args.target, Path(args.out) if args.out else None, args.maps, args.sonar,
                   _env_config(args.env_config))
    return 1 if blocked else 0


def cmd_list(args: argparse.Namespace) -> int:
    """Print what ships, one line each."""
    from sparus_gym.evaluation.listing import shipped

    for heading, items in shipped(args.kinds or None):
        print(f"{heading}:")
        width = max((len(name) for name, _ in items), default=0)
        for name, description in items:
            print(f"  {name.ljust(width)}  {description}".rstrip())
    return 0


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
                   help="shipped suite (<family>-eval, <family>-val, or benchmark: every eval suite) or suite YAML; "
                        "robustness: every eval suite under every condition (--conditions all)")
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
    e.add_argument("--conditions", metavar="FACTORS",
                   help="the robustness evaluation: run every suite and map under the condition presets "
                        "(configs/conditions/FACTOR-LEVEL.yaml, on top of --env-config) of these factors, comma-"
                        "separated (current,navigation,sonar) or all, at --levels; prints and writes the success "
                        "and collision rates by level, each policy's corruption errors (CE, mCE) against the dwa "
                        "(which runs too if not given) and robustness.png")
    e.add_argument("--levels", type=_levels, metavar="LEVELS",
                   help="severity levels of --conditions, comma-separated, of 0-5 (default: all; 0 is the env as "
                        "configured, the plain evaluation)")
    e.add_argument("--out", default="results", help="output folder (default: results)")
    again = e.add_mutually_exclusive_group()
    again.add_argument("--overwrite", action="store_true",
                       help="replace the files of an earlier evaluate in --out (those its results.json lists, and "
                            "nothing else); without it such a folder is refused")
    again.add_argument("--resume", action="store_true",
                       help="robustness evaluation: keep the (policy, target, condition) results --out holds, "
                            "saved as each completes, and run only the others (a stopped run, or more policies, "
                            "factors or levels); the same --episodes, --seed, suites and --env-config")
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


def _levels(text: str) -> list[int]:
    """The argparse type of a comma-separated list of severity levels (whole numbers; which exist is
    the conditions' to say)."""
    try:
        return [int(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of whole numbers: {text!r}") from None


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
