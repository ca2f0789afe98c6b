# Hyperparameters of configs/ppo/mixed.yaml in rl-baselines3-zoo's format, for
#   python -m rl_zoo3.train --algo ppo --env SparusMSIS-v0 --gym-packages sparus_gym \
#          --conf-file configs/zoo/ppo.yml
# (without --conf-file the zoo uses its own defaults for an env it does not know: it runs, untuned).
# The zoo evaluates `policy_kwargs` as Python itself; sparus-gym's own configs are plain data.
SparusMSIS-v0:
  n_envs: 8
  n_timesteps: !!float 3e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.99}"
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=[256, 256], activation_fn=nn.Tanh)"
