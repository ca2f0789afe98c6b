algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs:
  obs_mode: image
n_envs: 64
vec_env: batched
workers: 1
total_timesteps: 1000000
policy: MultiInputPolicy
hyperparams:
  n_steps: 32
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
    - 256
    - 256
    activation_fn: tanh
normalize:
  norm_obs: true
  norm_obs_keys:
  - nav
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
  episodes: 20
  freq: 250000
checkpoint_freq: 500000
seed: 0
init_from: null
pretrain: null
