# Evaluation suite: 100 generated dense rock fields (15-25 tall rocks per 1000 m^2, passages down to 2 m), with the default parameters.
# Seeds lie in the evaluation range [2e9, 2.1e9); training draws map seeds below 1e9.
name: clutter-eval
version: 1  # of its maps: goes up whenever they change (scores of older versions are not shown under this name)
family: clutter
seeds: {start: 2000000000, count: 100}
params: {}
