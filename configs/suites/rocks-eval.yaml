# Evaluation suite: 100 generated rock fields with the default parameters.
# Seeds lie in the evaluation range [2e9, 2.1e9); training draws map seeds below 1e9.
name: rocks-eval
version: 1  # of its maps: goes up whenever they change (scores of older versions are not shown under this name)
family: rocks
seeds: {start: 2000000000, count: 100}
params: {}
