algo: recurrent_ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {}
n_envs: 8
vec_env: subproc
workers: 1
total_timesteps: 2000000
policy: MlpLstmPolicy
hyperparams:
  n_steps: 128
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  policy_kwargs:
    net_arch:
    - 128
    lstm_hidden_size: 128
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
  freq: 250000
checkpoint_freq: 100000
seed: 0
init_from: null
pretrain: null
