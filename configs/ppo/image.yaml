# PPO with a CNN over the polar sonar image on every map family: MultiInputPolicy runs SB3's
# NatureCNN on the image (head positions x range bins, each position's latest beam, uint8) and an
# MLP on the navigation vector. The image is what the detector reads, before any thresholding or
# memory: the question is whether a network finds more in it than the detector's sectors give.
# sparus-gym train --config configs/ppo/image.yaml
algo: ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {obs_mode: image}
n_envs: 64
vec_env: batched
workers: 1
total_timesteps: 2e7
policy: MultiInputPolicy
# The image is scaled to [0, 1] by the policy; only the navigation vector gets running statistics.
normalize: {norm_obs: true, norm_obs_keys: [nav], norm_reward: true, gamma: 0.99}
hyperparams:
  n_steps: 32                   # 64 envs x 32 = 2048 steps per update, as configs/ppo/mixed.yaml
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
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
