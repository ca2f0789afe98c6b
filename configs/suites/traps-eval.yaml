# Evaluation suite: 100 generated concave formations (U, L and V bays) among scattered rocks, with the default parameters.
# Seeds lie in the evaluation range [2e9, 2.1e9); training draws map seeds below 1e9.
name: traps-eval
version: 2  # of its maps: goes up whenever they change (scores of older versions are not shown under this name)
family: traps
seeds: {start: 2000000000, count: 100}
params: {}
