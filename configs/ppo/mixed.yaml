# PPO from scratch on every map family (one drawn each episode, the env's default), default `sectors`
# observation: the recipe "PPO from scratch" of docs/experiments.md (47.5 % validation success at 500k
# steps, 44 % at 1M) and the Training page's first example; the base config of configs/tune/mixed.yaml.
# sparus-gym train --config mixed
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {}                  # default env: map family drawn per episode, obs_mode sectors
# 64 envs on one simulation core in this process.
n_envs: 64
vec_env: batched
workers: 1
total_timesteps: 2e7
policy: MlpPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
hyperparams:
  n_steps: 32                   # 64 envs x 32 = 2048 steps per update (17 min of simulated time)
  batch_size: 256
  n_epochs: 10
  gamma: 0.99                   # 0.5 s control period: a horizon of ~100 steps (50 s, ~50 m)
  gae_lambda: 0.95
  learning_rate: 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
eval:
  suites: [rocks-val, columns-val, traps-val, currents-val, clutter-val, decoys-val]
  episodes: 20
  freq: 500000
checkpoint_freq: 500000
seed: 0
