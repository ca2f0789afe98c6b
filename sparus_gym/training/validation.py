"""Validation during training: a model's rates on the validation suites, and how they rank."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from sparus_gym.config import MAP_KEYS
from sparus_gym.evaluation.episodes import Target, run_batched
from sparus_gym.evaluation.metrics import OUTCOMES
from sparus_gym.evaluation.models import LearnedPolicy
from sparus_gym.training.config import TrainConfig, TrainingError

__all__ = ["append_csv", "best_score", "validate", "validation_score"]


def validate(model: Any, cfg: TrainConfig) -> dict[str, Any]:
    """Rates of ``model``'s deterministic policy on the validation suites of ``cfg``: success and
    collisions per suite and over all, and the mean episode reward."""
    policy = LearnedPolicy(model, model.get_vec_normalize_env())
    # The suites fix the maps; the rest of the training env's config applies.
    env_config = {k: v for k, v in cfg.env_kwargs.items() if k not in MAP_KEYS}
    row: dict[str, Any] = {}
    results = []
    for suite in cfg.eval.suites:
        # Episode i of a suite uses its i-th map and seed i, as `sparus-gym evaluate --seed 0`.
        rs = run_batched(policy, "training", Target("suite", suite), list(range(cfg.eval.episodes)), 0, env_config)
        name = Path(suite).stem
        row[f"{name}_success_rate"] = _rate(rs, "success")
        row[f"{name}_collision_rate"] = _rate(rs, "collision")
        results += rs
    row["success_rate"] = _rate(results, "success")
    row["collision_rate"] = _rate(results, "collision")
    row["mean_reward"] = round(float(np.mean([r.total_reward for r in results])), 3)
    return row


def _rate(results: list[Any], outcome: str) -> float:
    assert outcome in OUTCOMES
    return round(sum(r.outcome == outcome for r in results) / len(results), 4)


def validation_score(row: dict[str, Any]) -> tuple[float, float, float]:
    """How validations rank (higher is better): success rate, then fewer collisions, then mean reward."""
    return float(row["success_rate"]), -float(row["collision_rate"]), float(row["mean_reward"])


def best_score(file: Path) -> tuple[float, float, float] | None:
    """The best :func:`validation_score` of the rows of ``evaluations.csv`` ``file`` (None: none yet)."""
    if not file.is_file():
        return None
    with open(file) as f:
        rows = list(csv.DictReader(f))
    try:
        scores = [validation_score(r) for r in rows]
    except (KeyError, TypeError, ValueError) as exc:
        raise TrainingError(f"{file}: damaged: a row lacks the rates or a rate is not a number "
                            f"({type(exc).__name__}: {exc})") from exc
    return max(scores) if scores else None


def append_csv(file: Path, row: dict[str, Any]) -> None:
    """Append ``row`` to CSV ``file``, with a header if the file is new."""
    new = not file.is_file()
    with open(file, "a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(row))
        if new:
            writer.writeheader()
        writer.writerow(row)
