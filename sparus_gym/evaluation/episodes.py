"""One evaluation loop for scripted and learned policies: episodes on suites or maps, and their summary.

Every episode is fixed by its index: the env is reset with ``seed + i`` and, on a suite, with the
suite's ``i``-th map seed, so results do not depend on the number of worker processes.
"""

from __future__ import annotations

import functools
import math
import multiprocessing
import statistics
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from sparus_gym.config import MAP_KEYS, ConfigError, config_differences, make_config
from sparus_gym.envs import warm_up
from sparus_gym.envs.video import Recorder
from sparus_gym.evaluation.metrics import OUTCOMES, classify, spl, wilson_interval
from sparus_gym.maps import Map, Suite, load_map, load_suite, resolve_map, shortest_path_length
from sparus_gym.workers import starting_workers, worker_init

__all__ = [
    "BACKENDS",
    "BATCH",
    "EpisodeResult",
    "Job",
    "Target",
    "check_backend",
    "check_scorable",
    "env_mismatch",
    "episode_jobs",
    "evaluate",
    "make_policy",
    "modes_of",
    "reset_options",
    "run_batched",
    "run_episode",
    "run_jobs",
    "summarize",
    "trained_env",
]


@dataclass(frozen=True)
class Target:
    """What to evaluate on: a shipped suite (``kind="suite"``) or one map (``kind="map"``)."""

    kind: str  # "suite" or "map"
    name: str  # suite name or path, or map name or path
    world: Map | None = None  # a map object to use instead of loading ``name`` (tests, notebooks)

    def map_seed(self, episode: int) -> int | None:
        """Map seed of an episode on a generated suite (None on a fixed map or a suite of map files)."""
        if self.kind != "suite":
            return None
        suite = _suite(self.name)
        if episode >= len(suite):
            raise ValueError(f"suite {self.name!r} has {len(suite)} maps; episode {episode} asked for")
        return suite.seeds[episode] if suite.seeds else None

    def env_kwargs(self) -> dict[str, Any]:
        """``gym.make`` keywords that select this target's maps (a suite of map files: none, each
        episode's map comes with its reset)."""
        if self.kind != "suite":
            return {} if self.world is not None else {"map": self.name}
        suite = _suite(self.name)
        if suite.files:
            return {}
        return {"map": suite.family, "map_params": {suite.family: dict(suite.params)}}


@dataclass
class EpisodeResult:
    """One episode's outcome and measurements."""

    policy: str
    target: str
    episode: int
    seed: int
    map_seed: int | None
    map_name: str
    outcome: str
    steps: int
    time_s: float
    path_length: float  # true distance driven [m]
    shortest_path: float  # shortest collision-free path for the hull on the true map [m]
    min_clearance: float  # [m], capped at the env's clearance cap
    total_reward: float
    total_cost: float
    decision_ms_median: float
    video: str | None = None  # the episode's GIF, when recorded
    decision_ms: list[float] = field(default_factory=list, repr=False)
    trace: dict[str, Any] | None = field(default=None, repr=False)

    @property
    def stem(self) -> str:
        """File-name stem of this episode's figures and video."""
        policy = Path(self.policy)
        # Runs all name their models best_model.zip: the run folder tells them apart.
        label = f"{policy.parent.name}-{policy.stem}" if policy.suffix == ".zip" else self.policy
        return f"episode-{label}-{Path(self.target).stem}-{self.episode}"

    def row(self) -> dict[str, Any]:
        """The CSV row: everything but the per-step lists."""
        d = asdict(self)
        d.pop("decision_ms")
        d.pop("trace")
        return d


def make_policy(spec: str, vecnormalize: str | bool | None = None, env_config: dict[str, Any] | None = None
                ) -> tuple[Any, dict[str, str]]:
    """The policy ``spec`` names and the env keywords of its interface: the ``obs_mode`` it reads and
    the ``action_mode`` its actions are meant for.

    ``spec`` is a scripted baseline (``sparus_gym.baselines.BASELINES``), made for the env
    ``env_config`` (its sensor, vehicle and observation scales), a shipped agent (checked
    against its SHA-256 first, ``sparus_gym.agents``) or the path of a model zip, whose statistics
    ``vecnormalize`` gives (see :func:`~sparus_gym.evaluation.models.load_policy`).
    """
    from sparus_gym.agents import agent_names
    from sparus_gym.baselines import BASELINES, make_baseline

    if spec in BASELINES:
        policy: Any = make_baseline(spec, env_config)
        return policy, modes_of(policy)
    # A folder is meant as a model too (a training run's): loading it says which models the run holds.
    if spec in agent_names() or spec.endswith(".zip") or Path(spec).exists():
        policy = _learned(spec, vecnormalize)
        return policy, modes_of(policy)
    raise ValueError(
        f"unknown policy {spec!r}: not a baseline ({', '.join(BASELINES)}), a shipped agent "
        f"({', '.join(agent_names()) or 'none'}) or a model .zip"
    )


def modes_of(policy: Any) -> dict[str, str]:
    """The env keywords of ``policy``'s interface (see :func:`make_policy`)."""
    return {"obs_mode": policy.obs_mode, "action_mode": policy.action_mode}


def trained_env(spec: str) -> tuple[str, dict[str, Any]] | None:
    """For a learned policy ``spec``, where its training env keywords are recorded and what they are:
    a shipped agent's manifest entry, or the ``config.yaml`` of the run folder holding a model zip.
    None for a baseline, or where nothing records them."""
    from sparus_gym.agents import agent_env_kwargs, agent_names
    from sparus_gym.baselines import BASELINES
    from sparus_gym.evaluation.models import training_env_kwargs

    if spec in BASELINES:
        return None
    if spec in agent_names():
        kwargs = agent_env_kwargs(spec)
        return None if kwargs is None else (f"the manifest of agent {spec}", kwargs)
    found = training_env_kwargs(spec)
    return None if found is None else (str(found[0]), found[1])


def env_mismatch(spec: str, env_config: dict[str, Any]) -> str | None:
    """What differs between the env a learned policy was trained on and ``env_config``, in words; None
    if nothing does or nothing records it. The map (each target sets its own), the observation and
    action modes (a model has its own) and the reward (which the policy never sees) are not compared."""
    trained = trained_env(spec)
    if trained is None:
        return None
    source, kwargs = trained
    try:
        theirs = make_config(**kwargs)
    except ConfigError as exc:
        return f"{spec}: the env config it was trained with ({source}) is not valid here ({exc}), so it is not compared"
    diff = config_differences(theirs, make_config(env_config), ignore=(*MAP_KEYS, "obs_mode", "action_mode", "reward"))
    if not diff:
        return None
    fields = ", ".join(f"{k} {a!r} there, {b!r} here" for k, (a, b) in diff.items())
    return (f"{spec} was trained on another env config ({source}): {fields}; to score it as trained, give those "
            "values with --env-config")


@functools.lru_cache(maxsize=8)
def _learned(spec: str, vecnormalize: str | bool | None) -> Any:
    """A model loads once per process: it keeps no state between episodes (a recurrent policy's
    state is passed in and out of ``predict``)."""
    from sparus_gym.agents import agent_files, agent_names
    from sparus_gym.evaluation.models import load_policy

    if spec in agent_names():
        return load_policy(agent_files(spec)["model"])
    return load_policy(spec, vecnormalize=vecnormalize)


class _Episode:
    """The measurements of one episode as it runs, step by step."""

    def __init__(self, target: Target, episode: int, seed: int, info: dict[str, Any], keep_trace: bool) -> None:
        self.target, self.episode, self.seed = target, episode, seed
        self.map_seed = target.map_seed(episode)
        self.trace: dict[str, Any] | None = (
            {"t": [0.0], "pose": [info["pose"]], "pose_est": [info["pose_est"]], "sensed": []} if keep_trace else None)
        self.path, self.prev = 0.0, info["pose"]
        self.min_clearance, self.total_reward, self.total_cost = info["clearance"], 0.0, 0.0
        self.decisions: list[float] = []

    def record(self, reward: Any, info: dict[str, Any], decision_ms: float, sensed: np.ndarray | None = None) -> None:
        """One step's measurements; ``sensed``, the step's new detections (navigation frame), for a trace."""
        self.decisions.append(decision_ms)
        self.total_reward += float(reward)
        self.total_cost += float(info["cost"])
        self.path += math.dist(self.prev[:2], info["pose"][:2])
        self.prev = info["pose"]
        self.min_clearance = min(self.min_clearance, info["clearance"])
        if self.trace is not None:
            self.trace["t"].append(info["time"])
            self.trace["pose"].append(info["pose"])
            self.trace["pose_est"].append(info["pose_est"])
            if sensed is not None and len(sensed):
                self.trace["sensed"].append(sensed)

    def result(self, policy: Any, policy_name: str, world_map: Map, hull: float, info: dict[str, Any],
               truncated: bool, aborted: bool) -> EpisodeResult:
        if self.trace is not None:
            plan = getattr(policy, "plan_history", None)
            self.trace["plan"] = plan() if callable(plan) else None
            self.trace["map"] = world_map
            occupancy = getattr(policy, "occupancy", None)
            self.trace["occupancy"] = occupancy() if callable(occupancy) else None
        return EpisodeResult(
            policy=policy_name,
            target=self.target.name,
            episode=self.episode,
            seed=self.seed,
            map_seed=self.map_seed,
            map_name=world_map.name,
            outcome=classify(info, truncated, aborted),
            steps=len(self.decisions),
            time_s=float(info["time"]),
            path_length=self.path,
            shortest_path=shortest_path_length(world_map, clearance=hull, hull_radius=hull),
            min_clearance=float(self.min_clearance),
            total_reward=self.total_reward,
            total_cost=self.total_cost,
            decision_ms_median=statistics.median(self.decisions),
            decision_ms=self.decisions,
            trace=self.trace,
        )


def _sensed(sim: Any, row: int) -> np.ndarray:
    """Env ``row``'s detections of the last step, in its navigation frame."""
    env, xy = sim.last_detections
    return xy[env == row]


@functools.lru_cache(maxsize=64)
def _suite(name: str) -> Suite:
    """A suite, read once per process: every episode's reset asks for it."""
    return load_suite(name)


def reset_options(target: Target, episode: int) -> dict[str, Any] | None:
    if target.world is not None:
        return {"map": target.world}
    if target.kind == "suite" and (world := _suite(target.name).map_file(episode)) is not None:
        return {"map": world}
    map_seed = target.map_seed(episode)
    return {"map_seed": map_seed} if map_seed is not None else None


def run_episode(
    policy: Any,
    env: gym.Env,
    policy_name: str,
    target: Target,
    episode: int,
    seed: int,
    keep_trace: bool = False,
    recorder: Recorder | None = None,
) -> EpisodeResult:
    """Run one episode of ``policy`` in ``env`` and measure it; ``recorder`` gets its rendered frames."""
    from sparus_gym.baselines.base import Expert

    if hasattr(policy, "check_space"):  # a learned model reads one observation space only
        policy.check_space(env.observation_space)
    obs, info = env.reset(seed=seed, options=reset_options(target, episode))
    world_map: Map = env.unwrapped.map  # type: ignore[attr-defined]
    hull = env.unwrapped.config.vehicle.hull_radius  # type: ignore[attr-defined]
    expert = policy if isinstance(policy, Expert) else None  # handed the truth, which only dwa-oracle reads
    if expert is not None:
        expert.use_true_map(world_map, hull)
    if recorder:
        recorder.step(env)
    run = _Episode(target, episode, seed, info, keep_trace)
    state, start = None, np.ones(1, dtype=bool)
    terminated = truncated = aborted = False
    while not (terminated or truncated or aborted):
        if expert is not None:
            expert.use_true_pose(info["pose"])
        tick = time.perf_counter()
        action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
        decision = (time.perf_counter() - tick) * 1e3
        start = np.zeros(1, dtype=bool)
        obs, reward, terminated, truncated, info = env.step(action)
        aborted = bool(getattr(policy, "gave_up", False))
        run.record(reward, info, decision, _sensed(env.unwrapped.sim, 0) if keep_trace else None)  # type: ignore[attr-defined]
        if recorder:
            recorder.step(env, final=terminated or truncated or aborted)
    return run.result(policy, policy_name, world_map, hull, info, truncated, aborted)


def run_batched(
    policy: Any,
    policy_name: str,
    target: Target,
    episodes: list[int],
    seed: int,
    env_config: dict[str, Any] | None = None,
    batch: int = 16,
    keep_trace: set[int] | None = None,
) -> list[EpisodeResult]:
    """Episodes ``episodes`` of a learned ``policy`` on the native vector env, ``batch`` at a time,
    with one batched ``predict`` per step; the same results as :func:`run_episode` one by one.

    A decision's time is its batch call's divided by the episodes in it.
    """
    from sparus_gym import MAX_EPISODE_STEPS
    from sparus_gym.envs.sparus_msis import check_actions
    from sparus_gym.envs.stepping import Step
    from sparus_gym.envs.vector import SparusMSISVectorEnv

    n = max(1, min(batch, len(episodes)))
    venv = SparusMSISVectorEnv(n, config=env_config, max_episode_steps=MAX_EPISODE_STEPS,
                               **modes_of(policy), **target.env_kwargs())
    policy.check_space(venv.single_observation_space)
    envs, sim, hull = venv.batch, venv.sim, venv.config.vehicle.hull_radius
    queue = list(episodes)
    slots: list[_Episode | None] = [None] * n
    results: dict[int, EpisodeResult] = {}
    starts = np.ones(n, dtype=bool)
    decision = 0.0

    def begin(i: int) -> None:
        """The next episode in env ``i``; none left, it stays ended and sits out the steps."""
        if not queue:
            slots[i] = None
            return
        episode = queue.pop(0)
        envs.reset(i, seed + episode, reset_options(target, episode))
        first = envs.info_rows(rows=[i])[0]
        slots[i] = _Episode(target, episode, seed + episode, first, episode in (keep_trace or ()))
        starts[i] = True

    def record(i: int, step: Step, info: dict[str, Any]) -> _Episode:
        run = slots[i]
        assert run is not None
        run.record(float(step.result.reward[i]), info, decision, _sensed(sim, i) if run.trace is not None else None)
        return run

    def finish(i: int, step: Step) -> None:
        """Env ``i``'s episode ended at ``step``: its last step and its result, taken before the next
        episode starts there."""
        info = step.info_rows([i])[0]
        run, world_map = record(i, step, info), sim.maps[i]
        assert world_map is not None
        results[run.episode] = run.result(policy, policy_name, world_map, hull, info, bool(step.result.truncated[i]),
                                          False)
        begin(i)

    for i in range(n):
        begin(i)
    state = None
    obs = sim.observe()
    while any(slot is not None for slot in slots):
        live = np.array([slot is not None for slot in slots])
        tick = time.perf_counter()
        actions, state = policy.predict(obs, state=state, episode_start=starts.copy(), deterministic=True)
        decision = (time.perf_counter() - tick) * 1e3 / live.sum()
        starts[:] = False
        step = envs.step(check_actions(actions, n), live=live, restart=finish)
        going = np.flatnonzero(live & ~step.ended).tolist()
        for i, info in zip(going, step.info_rows(going), strict=True):
            record(i, step, info)
        obs = step.obs
    venv.close()
    return [results[e] for e in episodes]


def _job(args: tuple[str, Target, int, int, dict[str, Any], bool, str | None, str | bool | None]) -> EpisodeResult:
    policy_name, target, episode, seed, env_config, keep_trace, record_dir, vecnormalize = args
    import sparus_gym  # noqa: F401 (registers the env in worker processes)

    policy, modes = make_policy(policy_name, vecnormalize, env_config)
    kwargs: dict[str, Any] = {**modes, **target.env_kwargs()}
    env = gym.make("SparusMSIS-v0", render_mode="rgb_array" if record_dir else None, config=env_config, **kwargs)
    recorder = Recorder() if record_dir else None
    try:
        result = run_episode(policy, env, policy_name, target, episode, seed, keep_trace, recorder)
    finally:
        env.close()
    if recorder and record_dir:
        result.video = recorder.save(Path(record_dir) / f"{result.stem}.gif")
    return result


def _batch_job(args: tuple[str, Target, list[int], int, dict[str, Any], set[int], str | bool | None]
               ) -> list[EpisodeResult]:
    policy_name, target, episodes, seed, env_config, traced, vecnormalize = args
    import sparus_gym  # noqa: F401 (registers the env in worker processes)

    policy, _ = make_policy(policy_name, vecnormalize, env_config)
    return run_batched(policy, policy_name, target, episodes, seed, env_config, BATCH, traced)


def check_scorable(world: Map, hull_radius: float, where: str) -> None:
    """Refuse a map that no route from start to goal crosses with the hull: its shortest path, and so
    SPL, is undefined, and its episodes would be scored as the policy's failures. Generated maps are
    feasible by construction; a map file or a suite's map file is checked here.

    Raises:
        ValueError: Naming ``where`` (the map, or the suite and its map) and the hull's radius.
    """
    if not math.isfinite(shortest_path_length(world, clearance=hull_radius, hull_radius=hull_radius)):
        raise ValueError(f"{where}: no route from start to goal clears the hull (radius {hull_radius:g} m): "
                         "the map cannot be scored (SPL is undefined); open a way through")


def evaluate(
    policy_name: str,
    target: Target,
    episodes: int,
    seed: int = 0,
    env_config: dict[str, Any] | None = None,
    workers: int = 1,
    trace_episodes: set[int] | None = None,
    record_episodes: set[int] | None = None,
    record_dir: Path | None = None,
    progress: Callable[[Iterator[EpisodeResult], int], Iterator[EpisodeResult]] | None = None,
    vecnormalize: str | bool | None = None,
    backend: str = "local",
    address: str | None = None,
) -> list[EpisodeResult]:
    """Evaluate ``policy_name`` on ``episodes`` episodes of ``target``; results in episode order.

    Episodes in ``trace_episodes`` keep their trajectories (for figures); those in ``record_episodes``
    are rendered and written as GIFs into ``record_dir``. ``vecnormalize`` says where a model zip's
    statistics are (see :func:`~sparus_gym.evaluation.models.load_policy`). ``backend`` ``local`` runs the
    episodes here, or on ``workers`` processes; ``ray`` as Ray tasks on a local Ray or the cluster at
    ``address`` (:mod:`sparus_gym.evaluation.distributed`). Every episode's result depends on its seed alone, so
    the backends give the same results.
    """
    check_backend(backend, workers, address)
    jobs = episode_jobs(policy_name, target, episodes, seed, env_config, trace_episodes, record_episodes, record_dir,
                        vecnormalize)

    def warm() -> None:
        warm_up(config=env_config, **make_policy(policy_name, vecnormalize)[1], **target.env_kwargs())

    done = _flat(run_jobs(jobs, backend, workers, address, warm))
    return _in_order(progress(done, episodes) if progress else done)


#: One unit of work for a worker: a function of this package and its argument, which returns an
#: :class:`EpisodeResult` or a list of them.
Job = tuple[Callable[[Any], Any], Any]


def check_backend(backend: str, workers: int = 1, address: str | None = None) -> None:
    """Refuse a backend, worker count and address that do not go together."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend == "ray" and workers > 1:
        raise ValueError("workers applies to the local backend; Ray runs as many episodes at once as it has CPUs")
    if address is not None and backend != "ray":
        raise ValueError("an address applies to the ray backend")


def episode_jobs(
    policy_name: str,
    target: Target,
    episodes: int,
    seed: int = 0,
    env_config: dict[str, Any] | None = None,
    trace_episodes: set[int] | None = None,
    record_episodes: set[int] | None = None,
    record_dir: Path | None = None,
    vecnormalize: str | bool | None = None,
) -> list[Job]:
    """The jobs of :func:`evaluate`'s episodes (same arguments), for :func:`run_jobs`; the config, the
    target and its maps are checked here, before any worker starts."""
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    config = make_config(env_config)  # bad configs fail here, before any worker starts
    hull = config.vehicle.hull_radius
    if target.kind == "suite":
        target.map_seed(episodes - 1)
        suite = _suite(target.name)
        for file in suite.files[:episodes]:
            check_scorable(load_map(file), hull, f"suite {suite.name!r} ({target.name}): map {file}")
    else:
        world = target.world or resolve_map(target.name)
        if world is None:
            raise ValueError(f"--map needs a map file or a shipped map name, got {target.name!r}")
        check_scorable(world, hull, target.name)
    traced, recorded = trace_episodes or set(), record_episodes or set()
    if recorded and record_dir is None:
        raise ValueError("recording episodes needs a record_dir")
    # Learned policies run BATCH episodes at a time on the vector env (the same results as one by one);
    # scripted ones, and recorded episodes, one env each.
    learned = _is_learned(policy_name)
    alone = [i for i in range(episodes) if not learned or i in recorded]
    together = [i for i in range(episodes) if learned and i not in recorded]
    return [
        (_job, (policy_name, target, i, seed + i, env_config or {}, i in traced,
                str(record_dir) if i in recorded else None, vecnormalize))
        for i in alone
    ] + [
        (_batch_job, (policy_name, target, together[k : k + BATCH], seed, env_config or {}, traced, vecnormalize))
        for k in range(0, len(together), BATCH)
    ]


def run_jobs(jobs: list[Job], backend: str = "local", workers: int = 1, address: str | None = None,
             warm: Callable[[], None] | None = None) -> Iterator[Any]:
    """The results of ``jobs``, as they complete (in no fixed order: callers sort them), run here, on
    ``workers`` local processes or as Ray tasks (see :func:`evaluate`). ``warm`` runs first where the
    jobs are spread: it compiles the kernels once (:func:`~sparus_gym.envs.warm_up`) that the workers
    would otherwise all compile at once."""
    check_backend(backend, workers, address)
    spread = backend == "ray" or workers > 1
    if spread and warm is not None:
        warm()
    if backend == "ray":
        from sparus_gym.evaluation.distributed import ray_imap

        return ray_imap(_call, jobs, address)
    if workers > 1:
        return _pooled(jobs, workers)
    return map(_call, jobs)


def _pooled(jobs: list[Job], workers: int) -> Iterator[Any]:
    with starting_workers("spawn"):  # on Ctrl-C this process alone stops, and ends them
        pool = multiprocessing.get_context("spawn").Pool(workers, initializer=worker_init)
    with pool:
        yield from pool.imap_unordered(_call, jobs)


#: Where evaluation episodes run: here (or on local worker processes) or as Ray tasks.
BACKENDS = ("local", "ray")

#: Episodes a learned policy runs at a time on the vector env.
BATCH = 16


def _is_learned(spec: str) -> bool:
    from sparus_gym.agents import agent_names
    from sparus_gym.baselines import BASELINES

    return spec not in BASELINES and (spec in agent_names() or spec.endswith(".zip") or Path(spec).exists())


def _call(job: tuple[Callable[[Any], Any], Any]) -> Any:
    fn, args = job
    return fn(args)


def _flat(done: Iterator[Any]) -> Iterator[EpisodeResult]:
    for item in done:
        yield from (item if isinstance(item, list) else [item])


def _in_order(results: Iterator[EpisodeResult]) -> list[EpisodeResult]:
    return sorted(results, key=lambda r: r.episode)


#: What the benchmark summary averages over its suites.
BENCHMARK_RATES = ("success_rate", "collision_rate", "spl")


def summarize_benchmark(name: str, summaries: list[dict[str, Any]]) -> dict[str, Any]:
    """One policy's row over a benchmark: the mean of :data:`BENCHMARK_RATES` over its suites'
    summaries (each suite counts once, whatever its number of episodes)."""
    out: dict[str, Any] = {"policy": summaries[0]["policy"], "benchmark": name,
                           "suites": [s["suite"] for s in summaries]}
    for key in BENCHMARK_RATES:
        out[key] = statistics.fmean(s[key] for s in summaries)
    return out


def summarize(results: list[EpisodeResult]) -> dict[str, Any]:
    """The summary row of one (policy, target) evaluation."""
    n = len(results)
    out: dict[str, Any] = {"policy": results[0].policy, "suite": results[0].target, "episodes": n}
    for outcome in OUTCOMES:
        k = sum(r.outcome == outcome for r in results)
        out[f"{outcome}_rate"] = k / n
        out[f"{outcome}_rate_ci95"] = list(wilson_interval(k, n))
    success = [r.outcome == "success" for r in results]
    out["spl"] = spl(success, [r.shortest_path for r in results], [r.path_length for r in results])
    out["mean_path_length"] = statistics.fmean(r.path_length for r in results)
    reached = [r.time_s for r in results if r.outcome == "success"]
    out["mean_time_to_goal"] = statistics.fmean(reached) if reached else None
    out["mean_min_clearance"] = statistics.fmean(r.min_clearance for r in results)
    out["decision_ms_median"] = statistics.median(t for r in results for t in r.decision_ms)
    return out
