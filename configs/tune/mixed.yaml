# A short sweep of the mixed config's learning rate and clip range on every family: 4 trials of 100k steps,
# a demonstration of the machinery; raise total_timesteps for a real one.
# sparus-gym tune --config configs/tune/mixed.yaml --out sweeps/
train: mixed                          # base training config (configs/ppo/mixed.yaml)
overrides:                            # dotted keys of the training config, for every trial
  total_timesteps: 100000
  n_envs: 32
  eval.freq: 25000
  eval.episodes: 5
  checkpoint_freq: 50000
space:                                # each key with one of choice, grid, uniform, loguniform, randint
  hyperparams.learning_rate: {loguniform: [1.0e-4, 1.0e-3]}
  hyperparams.clip_range: {choice: [0.1, 0.2, 0.3]}
seeds: [0]
num_samples: 4
metric: success_rate                  # validation success over all the validation suites
mode: max
scheduler: asha                       # stop the worst trials at their validations
grace_period: 25000                   # env steps before ASHA may stop a trial
reduction_factor: 2
searcher: random                      # or optuna
cpus_per_trial: 1
