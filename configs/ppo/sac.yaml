# SAC (stable-baselines3) on every family: off-policy, so each env step is reused from the replay buffer.
# sparus-gym train --config configs/ppo/sac.yaml
algo: sac
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {}
n_envs: 4
vec_env: subproc
total_timesteps: 5e5
policy: MlpPolicy
normalize: null
hyperparams:
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  train_freq: 4
  gradient_steps: 4
  gamma: 0.99
  tau: 0.005
  learning_rate: 3e-4
  policy_kwargs: {net_arch: [256, 256]}
eval:
  suites: [rocks-val, columns-val, traps-val, currents-val, clutter-val, decoys-val]
  episodes: 20
  freq: 50000
checkpoint_freq: 50000
seed: 0
