"""Where the costmap-drift learner fails on currents: on the first 20 currents-val maps, each episode's outcome,
steps, the current's mean speed [m/s], its direction relative to the final heading [deg] and the observed drift
fields (along, across the heading, / 1 m/s).

python docs/results/ppo-costmap-drift-100/currents_diag.py MODEL.zip (the run's best_model.zip)
"""

import collections
import math
import sys

import gymnasium as gym

import sparus_gym  # noqa: F401  (registers the env)
from sparus_gym.evaluation import Target
from sparus_gym.models import load_policy

policy = load_policy(sys.argv[1])
target = Target("suite", "currents-val")
outcomes = collections.Counter()
for i in range(20):
    env = gym.make("SparusMSIS-v0", obs_mode=policy.obs_mode, **target.env_kwargs())
    obs, info = env.reset(seed=i, options={"map_seed": target.map_seed(i)})
    steps, done = 0, False
    while not done:
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        steps, done = steps + 1, terminated or truncated
    flow = env.unwrapped.sim.current
    relative = math.degrees(math.remainder(flow.mean_direction[0] - info["pose"][2], 2 * math.pi))
    outcome = ("success" if info["is_success"] else "collision" if info["collision"]
               else "out_of_bounds" if info["out_of_bounds"] else "timeout")
    outcomes[outcome] += 1
    drift = [round(float(v), 2) for v in obs["nav"][-2:]]
    print(i, outcome, steps, round(float(flow.mean_speed[0]), 2), round(relative), drift)
print(dict(outcomes))
