# The default study over 5 seeded splits by run instead of one:
#   snakemake -j2 --configfile config/repeated.yaml
# Repeat 0 is the default study's split (split.seed 42); repeats 1-4 use seeds derived from it.
# Each repeat runs its own feature selection, search, tuning and evaluation; the per-repeat
# tables are results/tables/repeat_<r>/, their mean and spread results/tables/overall.md.
#
# Methods: the thesis's three (halving, pc_compare, greedy_bic: Algorithms 1-3), greedy_aic
# (the best final GP of the first single split) and compositional (the project's own search,
# with the default study's budget). Left out to save time: subset_bic and forward_bic, whose
# search + evaluate cost 77 and 27 s per repeat (both datasets).
#
# Cost (2 cores): with the four other methods alone, 14 min 20 s wall for repeats 1-4 and the
# tables, repeat 0 already built by a default-study run (about 3.5 min per repeat, measured with
# a low-priority test run beside it). With compositional added (about 60 s more per repeat):
# 24 min 24 s for repeats 1-4 and the tables after a default-study run, measured with the full
# test suite running beside it for its first 17 minutes; expect about 19-20 min quiet.
# The seeds of search and evaluation stay fixed; only the split changes between repeats.

datasets:
  terra:
    label: TerRA-like (low fidelity)
    simulate: {fidelity: terra, runs: 200, seed: 1, soil_mode: narrow}
  scm:
    label: SCM-like (medium fidelity)
    simulate: {fidelity: scm, runs: 80, seed: 1, soil_mode: narrow}

target: force_x

features:
  near_zero_std: 0.005
  leak_columns: [force_y, force_z, torque_x, torque_y, torque_z]

split:
  train: 0.7
  validation: 0.2
  test: 0.1
  seed: 42
  repeats: 5

search:
  seed: 0
  methods: {halving: {}, pc_compare: {}, greedy_bic: {}, greedy_aic: {}, compositional: {}}

evaluate:
  seed: 0
