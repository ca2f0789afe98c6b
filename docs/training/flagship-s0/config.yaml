algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs:
  obs_mode: sectors-route-arcs
n_envs: 64
vec_env: batched
workers: 2
total_timesteps: 20000000
policy: MultiInputPolicy
hyperparams:
  n_steps: 32
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0001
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
  episodes: 20
  freq: 500000
checkpoint_freq: 500000
seed: 0
init_from: null
pretrain:
  expert: dwa
  steps: 30000
  round_steps: 30000
  beta:
  - 0.5
  - 0.25
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  families: []
  n_envs: 32
  workers: 2
  epochs: 10
  batch_size: 256
  learning_rate: 0.001
  value_epochs: 5
  holdout: 0.1
  anchor: 0.5
  anchor_steps: 2000000
