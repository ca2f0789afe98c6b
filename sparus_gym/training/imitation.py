"""Behaviour cloning and DAgger from a scripted policy, before PPO: a training config's ``pretrain:``.

Round 0 is behaviour cloning: the expert (a baseline of ``sparus_gym.baselines``, ``dwa`` by default)
drives the batched env and its actions label the learner's observations of the same steps. In each
DAgger round after it (Ross, Gordon & Bagnell, 2011) the learner drives — the expert instead, at each
step of each env, with probability ``beta`` of that round — while the expert runs in shadow on every
step, seeing what it always sees, and labels each state the learner reaches. After every round the
policy is fitted by maximum likelihood (``policy.evaluate_actions``) to all labels so far. The round
whose policy validated best starts PPO; its value head is fitted to the discounted (normalised)
returns of the collected episodes, so that PPO's first advantages are not the noise of an untrained
critic.

Observations are normalised with statistics of the behaviour-cloning data, which then start PPO's
``VecNormalize`` (observations and returns); they stay fixed while pretraining, so every round's fit
sees one scale. The run folder's ``pretrain/`` holds each round's labels (``round_<k>.npz``), the
policy fitted after it (``round_<k>.zip``, statistics beside it), ``pretrained.zip`` (after the value
fit) and ``pretrain.csv``; an interrupted pretraining goes on after its last complete round.
"""

from __future__ import annotations

import csv
import math
import multiprocessing
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sparus_gym.evaluation.models import map_obs

__all__ = ["CollectJob", "action_error", "collect", "expert_anchor", "fit_policy", "fit_values", "pretrain"]


@dataclass(frozen=True)
class CollectJob:
    """Steps of envs ``first`` to ``first + n_envs - 1`` of a round, labelled by a shadow expert; see
    :func:`collect`. Env ``g`` of the round starts with seed ``seed + g`` and draws maps of family
    ``families[g % len(families)]`` (the env's own distribution if there are none), whichever job runs it."""

    expert: str  # baseline name
    env_kwargs: dict[str, Any]  # the training env's keywords
    first: int
    n_envs: int
    steps: int  # steps of each env
    beta: float  # probability that the expert drives a step (1: behaviour cloning)
    seed: int
    families: tuple[str, ...] = ()
    learner: str | None = None  # model zip of the learner (needed when beta < 1)
    stats: str | None = None  # its VecNormalize statistics


def collect(job: CollectJob) -> dict[str, np.ndarray]:
    """Run ``job``: arrays with a leading time axis and an env axis.

    ``obs`` (or ``obs.<key>`` for dict observations) as the learner reads them, unnormalised;
    ``action`` the expert's label; ``reward``; ``done`` where an episode ended at that step (a
    collision, the goal, the time limit, or the expert giving up, after which its labels would mean
    nothing); ``expert`` where the expert drove.
    """
    from sparus_gym import MAX_EPISODE_STEPS
    from sparus_gym.baselines import make_baseline
    from sparus_gym.baselines.base import Expert
    from sparus_gym.envs.actions import expert_view
    from sparus_gym.envs.sparus_msis import check_actions, row_of
    from sparus_gym.envs.vector import SparusMSISVectorEnv
    from sparus_gym.evaluation.models import load_policy

    n = job.n_envs
    venv = SparusMSISVectorEnv(n, max_episode_steps=MAX_EPISODE_STEPS, **job.env_kwargs)
    envs, sim = venv.batch, venv.sim
    experts: list[Expert] = [make_baseline(job.expert, venv.config) for _ in range(n)]
    view = expert_view(venv.config, sim.max_beams, experts[0].obs_mode)
    learner = None if job.beta >= 1 else load_policy(job.learner or "", vecnormalize=job.stats or False)
    hull = venv.config.vehicle.hull_radius
    rng = np.random.default_rng((job.seed, job.first))
    starts = np.ones(n, dtype=bool)

    def begin(i: int, seed: int | None) -> None:
        g = job.first + i
        options = {"map": job.families[g % len(job.families)]} if job.families else None
        envs.reset(i, seed, options)
        starts[i] = True
        world_map = sim.maps[i]
        assert world_map is not None
        experts[i].use_true_map(world_map, hull)  # dwa-oracle plans on it (and on the true pose)

    for i in range(n):
        begin(i, job.seed + job.first + i)
    out: dict[str, list[Any]] = {"action": [], "reward": [], "done": [], "expert": []}
    observations: list[Any] = []
    obs = sim.observe()
    for _ in range(job.steps):
        seen, poses = view.observe(sim.snapshot()), envs.poses()
        labels = np.empty((n, 2), dtype=np.float32)
        for i in range(n):
            experts[i].use_true_pose(poses[i])
            labels[i] = experts[i].predict(row_of(seen, i), episode_start=starts[i : i + 1], deterministic=True)[0]
        expert_drives = rng.random(n) < job.beta
        actions = labels.copy()
        if learner is not None and not expert_drives.all():
            own, _ = learner.predict(obs, episode_start=starts.copy(), deterministic=True)
            actions[~expert_drives] = own[~expert_drives]
        starts[:] = False
        observations.append(obs)
        gave_up = np.array([e.gave_up for e in experts])
        step = envs.step(check_actions(actions, n), end=gave_up, restart=lambda i, _: begin(i, None))
        for key, value in zip(out, (labels, step.result.reward.astype(np.float32), step.ended, expert_drives),
                              strict=True):
            out[key].append(value)
        obs = step.obs
    venv.close()
    data = {key: np.stack(values) for key, values in out.items()}
    if isinstance(observations[0], dict):
        data.update({f"obs.{k}": np.stack([o[k] for o in observations]) for k in observations[0]})
    else:
        data["obs"] = np.stack(observations)
    return data


def _observations(data: dict[str, np.ndarray]) -> Any:
    """The observations of a data set (an array, or a dict of them), with their time and env axes."""
    if "obs" in data:
        return data["obs"]
    return {k[4:]: v for k, v in data.items() if k.startswith("obs.")}


def _rows(obs: Any, index: np.ndarray) -> Any:
    """``obs[index]``, of an array or of each array of a dict."""
    return map_obs(obs, lambda a: a[index])


def fit_policy(policy: Any, obs: Any, actions: np.ndarray, epochs: int, batch_size: int, learning_rate: float,
               seed: int) -> float:
    """Fit SB3 ``policy`` to ``actions`` at (normalised) ``obs`` by maximum likelihood; the mean negative
    log-likelihood of the last epoch."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    optimizer = torch.optim.Adam(policy.parameters(), lr=learning_rate)
    policy.set_training_mode(True)
    loss_sum = 0.0
    for _ in range(epochs):
        order, loss_sum = rng.permutation(len(actions)), 0.0
        for lo in range(0, len(order), batch_size):
            index = order[lo : lo + batch_size]
            loss_sum += _likelihood_step(policy, optimizer, _rows(obs, index), actions[index]) * len(index)
    policy.set_training_mode(False)
    return loss_sum / len(actions)


def _likelihood_step(policy: Any, optimizer: Any, obs: Any, actions: np.ndarray, weight: float = 1.0) -> float:
    """One gradient step of ``weight`` times the negative log-likelihood of ``actions`` at ``obs``; the
    (unweighted) loss."""
    import torch

    obs_t, _ = policy.obs_to_tensor(obs)
    _, log_prob, _ = policy.evaluate_actions(obs_t, torch.as_tensor(actions, dtype=torch.float32))
    loss = -log_prob.mean()
    optimizer.zero_grad()
    (weight * loss).backward()
    torch.nn.utils.clip_grad_norm_(policy.parameters(), 0.5)
    optimizer.step()
    return float(loss.detach())


def expert_anchor(folder: Path, weight: float, steps: int, batch_size: int, seed: int) -> Any:
    """A callback that keeps PPO near the expert early on: after each rollout, before PPO's update, as
    many maximum-likelihood steps on the pretraining labels in ``folder`` as PPO takes minibatches
    in one epoch, with the loss weighted by ``weight`` decaying linearly to 0 at ``steps`` env steps
    (PPO's own optimizer, so its learning rate and schedule apply)."""
    from stable_baselines3.common.callbacks import BaseCallback

    rounds = _Rounds(folder)
    data = [dict(np.load(rounds.data(k))) for k in range(rounds.done())]
    obs = _joined([map_obs(_observations(d), lambda a: a.reshape(-1, *a.shape[2:])) for d in data])
    actions = np.concatenate([d["action"].reshape(-1, 2) for d in data])

    class ExpertAnchor(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.rng = np.random.default_rng(seed)

        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            model: Any = self.model  # PPO
            w = weight * max(0.0, 1.0 - model.num_timesteps / steps)
            self.logger.record("pretrain/anchor_weight", w)
            if w <= 0:
                return
            policy, normalizer = model.policy, model.get_vec_normalize_env()
            losses = []
            for _ in range(max(model.n_steps * model.n_envs // batch_size, 1)):
                index = self.rng.integers(len(actions), size=batch_size)
                losses.append(_likelihood_step(policy, policy.optimizer, _normalized(normalizer, _rows(obs, index)),
                                               actions[index], w))
            self.logger.record("pretrain/anchor_nll", float(np.mean(losses)))

    return ExpertAnchor()


def fit_values(policy: Any, obs: Any, returns: np.ndarray, epochs: int, batch_size: int, learning_rate: float,
               seed: int) -> float:
    """Fit the value head of ``policy`` (its own layers only: a shared feature extractor keeps what the
    action fit made of it) to ``returns``; the mean squared error of the last epoch."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    own = [p for name, p in policy.named_parameters() if name.startswith(("mlp_extractor.value_net", "value_net"))]
    optimizer = torch.optim.Adam(own, lr=learning_rate)
    target = torch.as_tensor(returns, dtype=torch.float32)
    error = 0.0
    for _ in range(epochs):
        order, error = rng.permutation(len(returns)), 0.0
        for lo in range(0, len(order), batch_size):
            index = order[lo : lo + batch_size]
            obs_t, _ = policy.obs_to_tensor(_rows(obs, index))
            loss = torch.nn.functional.mse_loss(policy.predict_values(obs_t).flatten(), target[index])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            error += float(loss.detach()) * len(index)
    return error / len(returns)


def action_error(policy: Any, obs: Any, actions: np.ndarray) -> float:
    """Mean squared difference between the deterministic actions of ``policy`` and ``actions``."""
    predicted, _ = policy.predict(obs, deterministic=True)
    return float(np.mean((predicted - actions) ** 2))


def _discounted(reward: np.ndarray, done: np.ndarray, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """Each step's discounted return to its episode's end, and which steps have one (an episode cut
    by the end of collection has no known return)."""
    returns = np.zeros_like(reward)
    known = np.zeros(reward.shape, dtype=bool)
    g = np.zeros(reward.shape[1])
    finished = np.zeros(reward.shape[1], dtype=bool)
    for t in range(len(reward) - 1, -1, -1):
        finished |= done[t]
        g = reward[t] + gamma * g * ~done[t]
        returns[t], known[t] = g, finished
    return returns, known


def _running_returns(reward: np.ndarray, done: np.ndarray, gamma: float) -> np.ndarray:
    """The discounted sums ``VecNormalize`` scales rewards by, step by step as it would see them."""
    out = np.empty_like(reward)
    ret = np.zeros(reward.shape[1])
    for t in range(len(reward)):
        ret = ret * gamma + reward[t]
        out[t] = ret
        ret[done[t]] = 0.0
    return out


class _Rounds:
    """The files of ``pretrain/``: which rounds are complete, their data and policies."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder

    def data(self, k: int) -> Path:
        return self.folder / f"round_{k}.npz"

    def model(self, k: int) -> Path:
        return self.folder / f"round_{k}.zip"

    def done(self) -> int:
        """Number of complete rounds (a round is complete once its fitted policy is saved)."""
        k = 0
        while self.model(k).is_file() and self.data(k).is_file():
            k += 1
        return k


def pretrain(model: Any, settings: Any, env_kwargs: dict[str, Any], seed: int, folder: Path,
             validate: Callable[[Any], dict[str, Any]], log: Callable[[str], None] = print) -> None:
    """Pretrain PPO ``model`` (on its ``VecNormalize`` env, if any) as ``settings`` (a
    ``training.PretrainSettings``) says, into ``folder``; ``validate(model)`` gives a row of validation
    rates for ``pretrain.csv``. Complete rounds found in ``folder`` are loaded, not redone."""
    from sparus_gym.evaluation.models import save_model
    from sparus_gym.ticker import Ticker
    from sparus_gym.training.validation import append_csv, validation_score

    folder.mkdir(parents=True, exist_ok=True)
    normalizer = model.get_vec_normalize_env()
    final = folder / "pretrained.zip"
    if final.is_file():
        _load(model, final)
        log(f"pretraining: loaded {final}")
        return
    rounds = _Rounds(folder)
    complete = rounds.done()
    if complete:
        _load(model, rounds.model(complete - 1))
    data = [dict(np.load(rounds.data(k))) for k in range(complete)]
    betas = (1.0, *settings.beta)
    ticker = Ticker("pretraining", len(betas), "rounds", start=complete, write=log)
    for k in range(complete, len(betas)):
        tick = time.time()
        steps = settings.steps if k == 0 else settings.round_steps
        learner = None
        if betas[k] < 1:  # the workers load the learner as the last round left it
            learner = str(rounds.model(k - 1))
        new = _collect(settings, env_kwargs, betas[k], steps, seed + 1_000_003 * (k + 1), learner)
        np.savez_compressed(rounds.data(k), **new)  # type: ignore[arg-type]
        data.append(new)
        if k == 0 and normalizer is not None:
            _start_statistics(normalizer, new)
        row = _fit(model, normalizer, data, settings, seed + k)
        row = {"round": k, "beta": betas[k], "labels": int(new["action"].size // 2),
               "expert_share": round(float(new["expert"].mean()), 3), **row}
        save_model(model, rounds.model(k))
        row.update(validate(model))
        row["wall_s"] = round(time.time() - tick, 1)
        append_csv(folder / "pretrain.csv", row)
        log("pretraining " + ", ".join(f"{key} {value}" for key, value in row.items()))
        ticker.update(k + 1, force=True)
    # DAgger's guarantee is for the best policy of the sequence, not the last: PPO starts from the round
    # that validated best (the latest of equals, fitted to the most labels).
    with open(folder / "pretrain.csv") as f:
        scores = [(validation_score(r), int(r["round"])) for r in csv.DictReader(f)]
    best = max(scores)[1]
    if best != len(betas) - 1:
        _load(model, rounds.model(best))
        log(f"pretraining: PPO starts from round {best}, the best on validation")
    if settings.value_epochs:
        obs, returns = _value_targets(normalizer, data, model.gamma)
        if len(returns):
            error = fit_values(model.policy, obs, returns, settings.value_epochs, settings.batch_size,
                               settings.learning_rate, seed)
            log(f"pretraining: value head fitted to {len(returns)} returns (mean squared error {error:.4f})")
        else:
            log("pretraining: no episode ended within the collected steps: the value head is left untrained")
    save_model(model, final)


def _collect(settings: Any, env_kwargs: dict[str, Any], beta: float, steps: int, seed: int,
             learner: str | None) -> dict[str, np.ndarray]:
    """One round's labels (``steps`` at least) from ``settings.n_envs`` envs, split into one job per
    worker process; the data do not depend on the number of workers."""
    from sparus_gym.evaluation.models import vecnormalize_path

    per_env = math.ceil(steps / settings.n_envs)
    stats = None
    if learner is not None and vecnormalize_path(Path(learner)).is_file():
        stats = str(vecnormalize_path(Path(learner)))
    chunk = math.ceil(settings.n_envs / settings.workers)
    jobs = [CollectJob(settings.expert, env_kwargs, lo, min(chunk, settings.n_envs - lo), per_env, beta, seed,
                       tuple(settings.families), learner, stats)
            for lo in range(0, settings.n_envs, chunk)]
    if len(jobs) > 1:
        from sparus_gym.workers import starting_workers, worker_init

        with starting_workers("spawn"):  # on Ctrl-C this process alone stops, and ends them
            pool = multiprocessing.get_context("spawn").Pool(len(jobs), initializer=worker_init)
        with pool:
            parts = pool.map(collect, jobs)
    else:
        parts = [collect(job) for job in jobs]
    return {key: np.concatenate([p[key] for p in parts], axis=1) for key in parts[0]}


def _start_statistics(normalizer: Any, data: dict[str, np.ndarray]) -> None:
    """Start ``VecNormalize``'s running statistics from the behaviour-cloning data, as if it had
    stepped through it: the observations' mean and variance, and the returns' that scale rewards."""
    obs = map_obs(_observations(data), lambda a: a.reshape(-1, *a.shape[2:]))
    if normalizer.norm_obs:
        if isinstance(obs, dict):
            for key in normalizer.norm_obs_keys:
                normalizer.obs_rms[key].update(obs[key])
        else:
            normalizer.obs_rms.update(obs)
    if normalizer.norm_reward:
        normalizer.ret_rms.update(_running_returns(data["reward"], data["done"], normalizer.gamma).ravel())


def _fit(model: Any, normalizer: Any, data: list[dict[str, np.ndarray]], settings: Any, seed: int) -> dict[str, Any]:
    """Fit the policy to every label so far but those of each round's held-out envs; the fit's loss
    and the action error on the held-out labels before and after."""
    parts: dict[bool, tuple[list[Any], list[np.ndarray]]] = {False: ([], []), True: ([], [])}
    actions: Any
    for d in data:
        steps, n = d["action"].shape[:2]
        held = np.broadcast_to(np.arange(n) < math.ceil(settings.holdout * n), (steps, n))
        for which, (obs, actions) in parts.items():
            mask = held if which else ~held
            obs.append(_normalized(normalizer, _rows(_observations(d), mask)))
            actions.append(d["action"][mask])
    obs, actions = _joined(parts[False][0]), np.concatenate(parts[False][1])
    held_obs, held_actions = _joined(parts[True][0]), np.concatenate(parts[True][1])
    before = action_error(model.policy, held_obs, held_actions)
    loss = fit_policy(model.policy, obs, actions, settings.epochs, settings.batch_size, settings.learning_rate, seed)
    return {"nll": round(loss, 4), "held_action_mse_before": round(before, 4),
            "held_action_mse": round(action_error(model.policy, held_obs, held_actions), 4)}


def _normalized(normalizer: Any, obs: Any) -> Any:
    return obs if normalizer is None else normalizer.normalize_obs(obs)


def _joined(parts: list[Any]) -> Any:
    if isinstance(parts[0], dict):
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return np.concatenate(parts)


def _value_targets(normalizer: Any, data: list[dict[str, np.ndarray]], gamma: float) -> tuple[Any, np.ndarray]:
    """Normalised observations and the discounted returns of the rewards as PPO will see them, at
    every step whose episode ended within the data."""
    obs_parts, return_parts = [], []
    for d in data:
        reward = d["reward"] if normalizer is None else normalizer.normalize_reward(d["reward"])
        returns, known = _discounted(reward, d["done"], gamma)
        obs_parts.append(_normalized(normalizer, _rows(_observations(d), known)))
        return_parts.append(returns[known].astype(np.float32))
    return _joined(obs_parts), np.concatenate(return_parts)


def _load(model: Any, path: Path) -> None:
    """The policy weights and the normalisation statistics saved at ``path`` into ``model``."""
    from sparus_gym.evaluation.models import read_vecnormalize, vecnormalize_path

    model.set_parameters(str(path), exact_match=True, device="cpu")
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:
        saved = read_vecnormalize(vecnormalize_path(path), model.observation_space, "the model being pretrained")
        normalizer.obs_rms, normalizer.ret_rms = saved.obs_rms, saved.ret_rms
