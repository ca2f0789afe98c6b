# Trains the shipped agent ppo-mixed (agents/ppo-mixed.md): behaviour cloning from the DWA, six DAgger
# rounds with the DWA labelling in shadow the states the learner reaches, then PPO with the DWA's
# likelihood fading out, on every map family. The `sectors-route-arcs` observation gives the learner
# the sectors, the DWA's current estimate, the bearing of the route the DWA plans on the sonar's
# occupancy grid (sparus_gym.planning.route) and the fan of arcs rolled out on that grid
# (sparus_gym.planning.arcs): which turns stay clear for the DWA's 6 s horizon. ppo-mixed is this run's
# best validation model, at 3.5M PPO steps (the run was stopped at 4.21M).
# sparus-gym train --config arcs-bc            # writes runs/ppo-arcs-bc-0/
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
