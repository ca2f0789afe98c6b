# ppo-mixed fine-tuned on every family with a smoothness penalty on action changes: the one traced
# collision came with yaw commands flipping between -1 and +1 from step to step.
# sparus-gym train --config configs/ppo/mixed-smooth.yaml
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs:
  reward: {action_change: -0.1}  # -0.4 for a full flip of the yaw command
n_envs: 8
vec_env: subproc
total_timesteps: 6e5
policy: MlpPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
hyperparams:
  n_steps: 256                  # 8 envs x 256 = 2048 steps per update (17 min of simulated time)
  batch_size: 256
  n_epochs: 10
  gamma: 0.99                   # 0.5 s control period: a horizon of ~100 steps (50 s, ~50 m)
  gae_lambda: 0.95
  learning_rate: 1e-4          # fine-tuning: a third of the from-scratch rate
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {net_arch: [256, 256], activation_fn: tanh}
eval:
  suites: [rocks-val, columns-val, traps-val, currents-val, clutter-val, decoys-val]
  episodes: 20
  freq: 100000
checkpoint_freq: 100000
seed: 0
init_from: ppo-mixed            # the shipped agent (checked against its SHA-256), weights and statistics
