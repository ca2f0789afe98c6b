# The recipe of configs/ppo/route-bc.yaml on `sectors-route-arcs`: the route observation and the fan
# of arcs rolled out on the occupancy grid (sparus_gym.planning.arcs): which turns are clear for the DWA's 6 s
# horizon. The learner gets the DWA's plan, its current and what its trajectory scoring sees, and learns
# which turn to take: behaviour cloning and DAgger from the DWA, then PPO.
# sparus-gym train --config configs/ppo/arcs-bc.yaml
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {obs_mode: sectors-route-arcs}
n_envs: 64
vec_env: batched
workers: 2                      # the route's replanning dominates the env step: one process per core
total_timesteps: 2e7
policy: MultiInputPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
pretrain:
  expert: dwa
  steps: 30000                  # behaviour cloning: the DWA drives
  round_steps: 30000            # each DAgger round: the learner drives, the DWA labels in shadow
  beta: [0.5, 0.25, 0.0, 0.0, 0.0, 0.0]  # the DWA's share of the driving, round by round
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
