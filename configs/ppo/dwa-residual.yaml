# Residual PPO over the DWA (action_mode: dwa-residual, sparus_gym.envs.actions): the vehicle is sent the
# DWA's command plus the agent's action, so a zero action is the DWA, and PPO learns where to depart
# from it. The agent reads `sectors-route-arcs` and the DWA's command (`assist`).
# The DWA's decisions dominate the step: both cores run envs.
# Trains the shipped agent ppo-dwa-residual (agents/ppo-dwa-residual.md) with its card's overrides:
# currents maps 3x as often, learning rate 5e-5 and a smaller exploration noise (log std -2.0); the agent
# is the run's best validation model, at 100k steps (the run was stopped at 108k):
# sparus-gym train --config dwa-residual --env-kwargs 'map_weights={currents: 3}' \
#     --hyperparams learning_rate=5e-5 policy_kwargs.log_std_init=-2.0 --eval freq=100000 --name ppo-dwa-res-1
# As it stands, without the overrides, it is residual PPO from scratch on evenly drawn maps: 93 % and 95 %
# validation success at 50k and 100k steps against the DWA's 97.5 %; not shipped (docs/experiments.md).
# sparus-gym train --config dwa-residual
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs:
  obs_mode: sectors-route-arcs
  action_mode: dwa-residual
n_envs: 16
vec_env: batched
workers: 2
total_timesteps: 2e6
policy: MultiInputPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
hyperparams:
  n_steps: 128                  # 16 envs x 128 = 2048 steps per update
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 2e-4
  clip_range: 0.15
  ent_coef: 0.0
  # Exploration about the DWA's command: a standard deviation of 0.22 of the full command.
  policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -1.5}
eval:
  suites: [rocks-val, columns-val, traps-val, currents-val, clutter-val, decoys-val]
  episodes: 10
  freq: 200000
checkpoint_freq: 50000
seed: 1
