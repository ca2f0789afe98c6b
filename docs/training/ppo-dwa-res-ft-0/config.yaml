algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs:
  obs_mode: sectors-route-arcs
  action_mode: dwa-residual
  map_weights:
    currents: 3
  reward:
    proximity: -2.0
n_envs: 16
vec_env: batched
workers: 2
total_timesteps: 300000
policy: MultiInputPolicy
hyperparams:
  n_steps: 128
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 5.0e-05
  clip_range: 0.15
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
    - 256
    - 256
    activation_fn: tanh
    log_std_init: -2.0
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
  episodes: 20
  freq: 150000
checkpoint_freq: 50000
seed: 2
init_from: ppo-dwa-residual
pretrain: null
