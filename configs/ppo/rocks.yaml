# PPO from scratch on the rocks family only, default `sectors` observation: the Training page's example
# of a run on one family (docs/training.md).
# sparus-gym train --config rocks
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {map: rocks}
n_envs: 8
vec_env: subproc
total_timesteps: 1e6
policy: MlpPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
hyperparams:
  n_steps: 256                  # 8 envs x 256 = 2048 steps per update (17 min of simulated time)
  batch_size: 256
  n_epochs: 10
  gamma: 0.99                   # 0.5 s control period: a horizon of ~100 steps (50 s, ~50 m)
  gae_lambda: 0.95
  learning_rate: 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
eval:
  suites: [rocks-val]
  episodes: 20
  freq: 150000
checkpoint_freq: 100000
seed: 0
