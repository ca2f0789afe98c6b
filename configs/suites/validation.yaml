# Every family's validation suite (50 maps each, seeds from 1e9): for choosing among models, so that the
# evaluation suites of `benchmark` score only the one chosen. `sparus-gym evaluate --suite validation`.
name: validation
suites: [rocks-val, columns-val, traps-val, currents-val, clutter-val, decoys-val]
