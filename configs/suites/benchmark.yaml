# The benchmark: every family's evaluation suite (100 maps each). `sparus-gym evaluate --suite benchmark`
# runs each suite and prints, after the per-suite table, one row per policy with the means over them.
name: benchmark
suites: [rocks-eval, columns-eval, traps-eval, currents-eval, clutter-eval, decoys-eval]
