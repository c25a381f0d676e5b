"""shipfmu.tools: what several tools (trials, bench, sweep, the CLI, the examples) share.

The fmpy drivers that run an FMU file (drivers: simulate_turn, simulate_zigzag, Stepper,
FMURefused ...), the manoeuvre metrics (metrics), the plots (plotting), the bounded reading of
input files and the rule for output files (files), the --waves / --regular sea of the trials and the bench
(sea_option), Nonaka's free-surface theory (nonaka, numpy/scipy),
the writer of the table that shipfmu.model interpolates (nonaka_table) and the linear model of
`shipfmu linearize` (linearize: A, B, C, D, modes, Nomoto). None of it runs inside
an FMU.
"""
