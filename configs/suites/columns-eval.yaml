# Evaluation suite: 100 generated breakwaters of 1-3 rows of columns with a few openings, with the default parameters.
# Seeds lie in the evaluation range [2e9, 2.1e9); training draws map seeds below 1e9.
name: columns-eval
version: 1  # of its maps: goes up whenever they change (scores of older versions are not shown under this name)
family: columns
seeds: {start: 2000000000, count: 100}
params: {}
