# configs/ppo/arcs-finetune.yaml (the shipped ppo-mixed trained on with PPO, columns and currents maps
# three times as often), with the progress reward measured along the shortest path the hull can take
# through the true map (reward.progress_metric: geodesic): a detour along a breakwater to its opening
# pays as progress instead of costing it. The policy still sees only what the sonar has seen.
# sparus-gym train --config configs/ppo/arcs-geodesic.yaml
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs:
  obs_mode: sectors-route-arcs
  map_weights: {columns: 3, currents: 3}  # of every 10 episodes, 3 columns, 3 currents, 1 of each other family
  reward: {progress_metric: geodesic}
n_envs: 64
vec_env: batched
workers: 2                      # the route's replanning dominates the env step: one process per core
total_timesteps: 8e6
policy: MultiInputPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
init_from: ppo-mixed            # the shipped agent (checked against its SHA-256), weights and statistics
hyperparams:
  n_steps: 32                   # 64 envs x 32 = 2048 steps per update
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 1e-4           # the rate ppo-mixed was trained with
  clip_range: 0.1
  ent_coef: 0.0
  policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
eval:
  suites: [rocks-val, columns-val, traps-val, currents-val, clutter-val, decoys-val]
  episodes: 20
  freq: 500000
checkpoint_freq: 500000
seed: 1
