"""The evaluation layer: episodes of any policy on suites and maps (``episodes``), their metrics
(``metrics``), the policies it loads (``models``), its figures (``plots``), the Ray backend
(``distributed``), the listings of what can be evaluated (``listing``), what ``evaluate`` writes
(``report``), its robustness evaluation under the condition presets (``robustness``) and the scores
over training seeds with their bootstrap intervals (``aggregate``).

It imports the envs, the baselines and the maps; of the layers, only training and the CLI import it.
"""

from sparus_gym.evaluation.episodes import EpisodeResult, Target, evaluate, make_policy, run_episode, summarize

__all__ = ["EpisodeResult", "Target", "evaluate", "make_policy", "run_episode", "summarize"]
