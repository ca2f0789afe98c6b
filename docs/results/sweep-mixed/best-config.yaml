algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {}
n_envs: 32
vec_env: batched
workers: 1
total_timesteps: 100000
policy: MlpPolicy
hyperparams:
  n_steps: 32
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0005258695271413612
  clip_range: 0.1
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
    - 256
    - 256
    activation_fn: tanh
normalize:
  norm_obs: true
  norm_reward: true
  gamma: 0.99
eval:
  suites:
  - rocks-val
  - columns-val
  - traps-val
  - currents-val
  - clutter-val
  - decoys-val
  episodes: 5
  freq: 25000
checkpoint_freq: 50000
seed: 0
init_from: null
pretrain: null
