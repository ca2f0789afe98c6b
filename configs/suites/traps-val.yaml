# Validation suite: 50 generated concave formations (U, L and V bays) among scattered rocks, with the default parameters.
# Seeds lie in the validation range [1e9, 1.1e9): disjoint from training (below 1e9) and from the
# evaluation suites (from 2e9). For picking the best model during training.
name: traps-val
version: 2  # of its maps: goes up whenever they change (scores of older versions are not shown under this name)
family: traps
seeds: {start: 1000000000, count: 50}
params: {}
