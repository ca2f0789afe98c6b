# RecurrentPPO (sb3-contrib) with an LSTM policy on every family: the MSIS sees a ±59° sector at a
# time and the memory fades, so the state is partially observed and a recurrent policy may help.
# sparus-gym train --config configs/ppo/recurrent.yaml
algo: recurrent_ppo
env_id: sparus_gym:SparusMSIS-v0
env_kwargs: {}
n_envs: 8
vec_env: subproc
total_timesteps: 2e6
policy: MlpLstmPolicy
normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
hyperparams:
  n_steps: 128
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3e-4
  policy_kwargs: {net_arch: [128], lstm_hidden_size: 128, activation_fn: tanh}
eval:
  suites: [rocks-val, columns-val, traps-val, currents-val, clutter-val, decoys-val]
  episodes: 20
  freq: 150000
checkpoint_freq: 100000
seed: 0
