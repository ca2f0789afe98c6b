# The ten-minute recipe: ppo-mixed's observation (`sectors-route-arcs`) and its start from the planner,
# cut short: behaviour cloning of the DWA on 20k steps of every family, no DAgger round, then 100k PPO
# steps with the DWA's likelihood beside PPO's loss. It reproduces the README's ten-minute example.
# sparus-gym train --config quick-bc --out runs/ --name quick-bc-0   (its scores: docs/results/quick-bc-20)
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {obs_mode: sectors-route-arcs}
n_envs: 32
vec_env: batched
workers: 2
total_timesteps: 1e5
policy: MultiInputPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
pretrain:
  expert: dwa
  steps: 20000                  # behaviour cloning: the DWA drives
  round_steps: 20000
  beta: []                      # no DAgger round
  n_envs: 32
  workers: 2
  epochs: 10
  batch_size: 256
  learning_rate: 1e-3
  value_epochs: 5
  anchor: 0.5
  anchor_steps: 1e5
hyperparams:
  n_steps: 64                   # 32 envs x 64 = 2048 steps per update
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 1e-4
  clip_range: 0.1
  ent_coef: 0.0
  policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
eval:
  suites: [rocks-val, columns-val]
  episodes: 10
  freq: 100000
checkpoint_freq: 100000
seed: 0
