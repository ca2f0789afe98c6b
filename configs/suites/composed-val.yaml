# Validation suite: 50 generated composed layouts (walls, rows of piles and clusters of rocks at random angles, spacings and scales), with the default parameters; training-only, in no benchmark.
# Seeds from 1.05e9 in the validation range [1e9, 1.1e9): disjoint from training (below 1e9), from the
# other validation suites (1e9 to 1e9 + 49) and from the evaluation suites (from 2e9). For watching a
# training run that draws composed maps; composed has no evaluation suite.
name: composed-val
version: 1  # of its maps: goes up whenever they change (scores of older versions are not shown under this name)
family: composed
seeds: {start: 1050000000, count: 50}
params: {}
