# arcs-bc (the recipe of ppo-mixed, configs/ppo/arcs-bc.yaml) with the training-only composed layouts
# added to the training families: map_weights weighs composed 1 like each of the six others, so a
# seventh of the episodes, of the DAgger rounds' and of PPO's, meet walls, rows of piles and clusters of
# rocks at random angles, spacings and scales (docs/maps.md). Model selection stays on the six families'
# validation suites, as in arcs-bc; composed-val (sparus-gym evaluate --suite composed-val) shows how the
# run does on the composed maps themselves. For leaving a family out as well, weigh it 0:
# --env-kwargs map_weights.columns=0.
# sparus-gym train --config arcs-bc-composed   # writes runs/ppo-arcs-bc-composed-0/
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {obs_mode: sectors-route-arcs, map_weights: {composed: 1}}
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
