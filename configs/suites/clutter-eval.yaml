# Evaluation suite: 100 generated dense rock fields (15-25 tall rocks per 1000 m^2, passages down to 2 m), with the default parameters.
# Seeds lie in the evaluation range [2e9, 2.1e9); training draws map seeds below 1e9.
name: clutter-eval
family: clutter
seeds: {start: 2000000000, count: 100}
params: {}
