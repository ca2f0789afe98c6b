# The shipped ppo-mixed taken back to its teacher where it is weakest: DAgger rounds on columns and
# currents maps only, the learner (ppo-mixed) driving and the DWA labelling in shadow the states it
# reaches, fitted at a tenth of the from-scratch rate; then PPO on all families, columns and currents
# three times as often, with the DWA's likelihood fading out over the first 2M steps.
# sparus-gym train --config configs/ppo/arcs-dagger-ft.yaml
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs:
  obs_mode: sectors-route-arcs
  map_weights: {columns: 3, currents: 3}  # PPO: of every 10 episodes, 3 columns, 3 currents, 1 of each other family
n_envs: 64
vec_env: batched
workers: 2                      # the route's replanning dominates the env step: one process per core
total_timesteps: 8e6
policy: MultiInputPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
init_from: ppo-mixed            # the shipped agent (checked against its SHA-256), weights and statistics
pretrain:
  expert: dwa
  steps: 4000                   # round 0: a little of the DWA driving on these maps
  round_steps: 30000            # each DAgger round: the learner drives, the DWA labels in shadow
  beta: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  families: [columns, currents]
  n_envs: 32
  workers: 2
  epochs: 10
  batch_size: 256
  learning_rate: 1e-4           # a fine-tune: ppo-mixed's skill elsewhere is kept
  value_epochs: 0               # ppo-mixed's value head is kept
  anchor: 0.5
  anchor_steps: 2e6
hyperparams:
  n_steps: 32                   # 64 envs x 32 = 2048 steps per update
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 1e-4
  clip_range: 0.1
  ent_coef: 0.0
  policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
eval:
  suites: [rocks-val, columns-val, traps-val, currents-val, clutter-val, decoys-val]
  episodes: 20
  freq: 500000
checkpoint_freq: 500000
seed: 2
