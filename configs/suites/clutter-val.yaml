# Validation suite: 50 generated dense rock fields (15-25 tall rocks per 1000 m^2, passages down to 2 m), with the default parameters.
# Seeds lie in the validation range [1e9, 1.1e9): disjoint from training (below 1e9) and from the
# evaluation suites (from 2e9). For picking the best model during training.
name: clutter-val
version: 1  # of its maps: goes up whenever they change (scores of older versions are not shown under this name)
family: clutter
seeds: {start: 1000000000, count: 50}
params: {}
