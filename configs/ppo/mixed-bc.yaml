# Behaviour cloning from the DWA, DAgger rounds with the DWA labelling in shadow the states the learner
# reaches (sparus_gym.training.imitation), then PPO, on every map family and the `sectors` observation:
# the recipe of ppo-mixed from 0.5.0 to 0.8.0 (docs/experiments.md: 77.5 % validation success at 2.44M
# PPO steps) and the Training page's example of starting from the planner.
# sparus-gym train --config mixed-bc
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {}                  # default env: map family drawn per episode, obs_mode sectors
n_envs: 64
vec_env: batched
workers: 1
total_timesteps: 2e7
policy: MlpPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
pretrain:
  expert: dwa
  steps: 30000                  # behaviour cloning: the DWA drives
  round_steps: 30000            # each DAgger round: the learner drives, the DWA labels in shadow
  beta: [0.5, 0.25, 0.0, 0.0, 0.0, 0.0]  # the share of steps the DWA still drives, round by round
  n_envs: 32
  workers: 2                    # the DWA's decisions dominate: one process per core
  epochs: 10
  batch_size: 256
  learning_rate: 1e-3
  value_epochs: 5
  anchor: 0.5                   # the DWA's likelihood beside PPO's loss at first, fading out by 2M steps
  anchor_steps: 2e6
hyperparams:
  n_steps: 32                   # 64 envs x 32 = 2048 steps per update
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 1e-4           # fine-tuning: a third of plain PPO's, so the first updates keep the DWA's skill
  clip_range: 0.1
  ent_coef: 0.0
  policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
eval:
  suites: [rocks-val, columns-val, traps-val, currents-val, clutter-val, decoys-val]
  episodes: 20
  freq: 500000
checkpoint_freq: 500000
seed: 0
