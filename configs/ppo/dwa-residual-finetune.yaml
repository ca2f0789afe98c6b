# Fine-tuning the shipped ppo-dwa-residual (its weights and statistics, init_from) where the DWA is weakest,
# strong currents, with a proximity penalty twice the default's: with the default's, residual PPO learns
# to pass rocks ever closer, and a following current carries the hull into a rock it passes close to.
# The recipe of "ppo-dwa-residual trained on with a doubled proximity penalty" in docs/experiments.md:
# 98.3 % validation success at 150k steps and 96.7 % at 300k, against its start's 97.5 %; not shipped.
# sparus-gym train --config dwa-residual-finetune --total-timesteps 300000
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs:
  obs_mode: sectors-route-arcs
  action_mode: dwa-residual
  map_weights: {currents: 3}      # of every 8 episodes, 3 currents maps, 1 of each other family
  reward: {proximity: -2.0}       # per second, times (1 - clearance / 3 m)²
n_envs: 16
vec_env: batched
workers: 2
total_timesteps: 2e6
policy: MultiInputPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
init_from: ppo-dwa-residual       # the shipped agent (checked against its SHA-256), weights and statistics
hyperparams:
  n_steps: 128                    # 16 envs x 128 = 2048 steps per update
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 5e-5             # the rate ppo-dwa-residual was trained with
  clip_range: 0.15
  ent_coef: 0.0
  policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -2.0}
eval:
  suites: [rocks-val, columns-val, traps-val, currents-val, clutter-val, decoys-val]
  episodes: 20
  freq: 150000
checkpoint_freq: 50000
seed: 2
