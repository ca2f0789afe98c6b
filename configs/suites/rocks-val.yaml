# Validation suite: 50 generated rock fields with the default parameters, for picking the best
# model during training. Seeds lie in the validation range [1e9, 1.1e9): disjoint from training (below
# 1e9) and from the evaluation suites (from 2e9).
name: rocks-val
version: 1  # of its maps: goes up whenever they change (scores of older versions are not shown under this name)
family: rocks
seeds: {start: 1000000000, count: 50}
params: {}
