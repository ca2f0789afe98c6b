# PPO on both map families (rocks or columns drawn each episode), default `sectors` observation.
# sparus-gym train --config configs/ppo/mixed.yaml
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {}                  # default env: map family drawn per episode, obs_mode sectors
n_envs: 8
vec_env: subproc
total_timesteps: 3e6
policy: MlpPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
hyperparams:
  n_steps: 256                  # 8 envs x 256 = 2048 steps per update (17 min of simulated time)
  batch_size: 256
  n_epochs: 10
  gamma: 0.99                   # 0.5 s control period: a horizon of ~100 steps (50 s, ~50 m)
  gae_lambda: 0.95
  learning_rate: 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
eval:
  suites: [rocks-val, columns-val]
  episodes: 20
  freq: 150000
checkpoint_freq: 100000
seed: 0
