"""How much the DWA owes to its estimate of the current, on the first N maps of a suite.

python docs/results/dwa-current-probe/probe.py MODE N [SUITE]; MODE is ``default`` (the shipped DWA: readings
of the last 30 s), ``fast`` (``drift_time_constant`` 0.5 s: about one reading, what the DVL gives at once) or
``zero`` (the estimate held at zero). Episode i is reset with seed i, as ``sparus-gym evaluate --seed 0``.
"""

import collections
import sys

import gymnasium as gym
import numpy as np
from sparus_gym.baselines import make_baseline
from sparus_gym.baselines.dwa import DWAPolicy

from sparus_gym.evaluation import Target, run_episode

mode, n = sys.argv[1], int(sys.argv[2])
suite = sys.argv[3] if len(sys.argv) > 3 else "currents-val"
policy = make_baseline("dwa", **({"drift_time_constant": 0.5} if mode == "fast" else {}))
if mode == "zero":
    def _no_estimate(self, yaw, sway, yaw_rate):
        self.current = np.zeros(2)
    DWAPolicy._estimate_current = _no_estimate
target = Target("suite", suite)
outcomes = collections.Counter()
for i in range(n):
    env = gym.make("SparusMSIS-v0", obs_mode=policy.obs_mode, **target.env_kwargs())
    outcomes[run_episode(policy, env, "dwa", target, i, i).outcome] += 1
print(mode, suite, dict(outcomes))
