"""The Expert protocol: what the evaluation and the imitation's collection hand a scripted policy and read of it."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import sparus_gym.baselines as baselines
from sparus_gym.baselines import make_baseline
from sparus_gym.baselines.base import Expert

import sparus_gym  # noqa: F401 (registers the env)
from sparus_gym.evaluation.episodes import Target, run_episode
from sparus_gym.maps import Current, Goal, Map, Start, resolve_map
from sparus_gym.training.imitation import CollectJob, collect

OPEN = Map("open", (200.0, 100.0), 4.0, Start(10.0, 50.0, 0.3), Goal(190.0, 50.0, 2.5), (), Current(0.0, 0.0))


class Homing:
    """An expert of its own (no ScriptedPolicy): it steers for the goal of the true map by the true pose,
    and gives up after ``patience`` decisions of an episode."""

    obs_mode = "dict"

    def __init__(self, patience: int) -> None:
        self.patience = patience
        self.gave_up = False
        self.maps: list[tuple[Map, float]] = []
        self.poses: list[np.ndarray] = []  # the pose before each decision
        self.starts: list[np.ndarray] = []  # the pose before each episode's first decision
        self.labels: list[np.ndarray] = []
        self.decisions = 0

    def use_true_map(self, world_map: Map, hull_radius: float) -> None:
        self.maps.append((world_map, hull_radius))

    def use_true_pose(self, pose) -> None:
        self.poses.append(np.array(pose, dtype=float))

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        assert set(observation) >= {"beams", "pose", "goal"}  # the planners' dict observation
        if episode_start is not None and bool(np.asarray(episode_start).ravel()[0]):
            self.decisions, self.gave_up = 0, False
            self.starts.append(self.poses[-1])
        goal = self.maps[-1][0].goal
        x, y, yaw = self.poses[-1]
        turn = math.atan2(goal.y - y, goal.x - x) - yaw
        action = np.array([1.0, np.clip(math.remainder(turn, math.tau), -1.0, 1.0)], dtype=np.float32)
        self.decisions += 1
        self.gave_up = self.decisions >= self.patience
        self.labels.append(action)
        return action, state


def test_shipped_baselines_are_experts_and_a_learned_model_is_not():
    assert isinstance(Homing(1), Expert)
    assert all(isinstance(make_baseline(name), Expert) for name in baselines.BASELINES)

    class Learned:
        obs_mode = "sectors"

        def predict(self, observation, state=None, episode_start=None, deterministic=False):
            return np.zeros(2, dtype=np.float32), state

    assert not isinstance(Learned(), Expert)


def test_the_evaluation_hands_an_expert_the_truth_and_ends_the_episode_when_it_gives_up():
    expert = Homing(patience=8)
    env = gym.make("SparusMSIS-v0", obs_mode="dict")
    result = run_episode(expert, env, "homing", Target("map", OPEN.name, OPEN), 0, 3, keep_trace=True)
    hull = env.unwrapped.config.vehicle.hull_radius
    assert expert.maps == [(OPEN, hull)]
    assert result.outcome == "aborted" and result.steps == 8
    # Before each decision, the true pose the step left (the trace's), not the navigation estimate.
    assert np.array_equal(np.array(expert.poses), np.array(result.trace["pose"][:-1]))
    assert not np.array_equal(np.array(expert.poses), np.array(result.trace["pose_est"][:-1]))
    assert np.array_equal(expert.starts[0], [OPEN.start.x, OPEN.start.y, OPEN.start.heading])


def test_the_collection_labels_with_an_expert_that_reads_the_truth_and_restarts_it_when_it_gives_up(monkeypatch):
    made: list[Homing] = []

    def make(name, env_config=None, **overrides):
        made.append(Homing(patience=5))
        return made[-1]

    monkeypatch.setattr(baselines, "make_baseline", make)
    data = collect(CollectJob("homing", {"map": "breakwater"}, first=0, n_envs=2, steps=12, beta=1.0, seed=5))
    world = resolve_map("breakwater")
    start = [world.start.x, world.start.y, world.start.heading]
    assert len(made) == 2 and data["expert"].all()
    for i, expert in enumerate(made):
        np.testing.assert_array_equal(data["action"][:, i], np.array(expert.labels))  # its actions are the labels
        # It gives up at its 5th decision: the episode ends there and the next starts, with the truth handed again.
        assert data["done"][:, i].tolist() == [t % 5 == 4 for t in range(12)]
        assert [m.name for m, _ in expert.maps] == ["breakwater"] * 3
        assert len(expert.starts) == 3 and all(np.array_equal(s, start) for s in expert.starts)
        assert len(expert.poses) == 12
