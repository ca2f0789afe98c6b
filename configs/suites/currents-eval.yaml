# Evaluation suite: 100 generated rocks and piles under a 0.3-0.6 m/s current, with the default parameters.
# Seeds lie in the evaluation range [2e9, 2.1e9); training draws map seeds below 1e9.
name: currents-eval
version: 1  # of its maps: goes up whenever they change (scores of older versions are not shown under this name)
family: currents
seeds: {start: 2000000000, count: 100}
params: {}
