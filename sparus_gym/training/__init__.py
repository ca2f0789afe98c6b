"""The training layer: configs (``config``), a run's lifecycle from start to summary (``run``),
validation during training (``validation``), imitation of a scripted expert before PPO
(``imitation``), hyperparameter sweeps (``sweeps``) and the batched SB3 ``VecEnv`` (``sb3``).

It sits on top: it imports the evaluation, the envs and the baselines, and nothing imports it but the CLI.
"""

from sparus_gym.training.config import TrainConfig, TrainingError, load_train_config
from sparus_gym.training.run import resume, train

__all__ = ["TrainConfig", "TrainingError", "load_train_config", "resume", "train"]
