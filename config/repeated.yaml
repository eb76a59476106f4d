# The default study over 5 seeded splits by run instead of one:
#   snakemake -j2 --configfile config/repeated.yaml
# Repeat 0 is the default study's split (split.seed 42); repeats 1-4 use seeds derived from it.
# Each repeat runs its own feature selection, search, tuning and evaluation; the per-repeat
# tables are results/tables/repeat_<r>/, their mean and spread results/tables/overall.md.
#
# Methods: the thesis's three (halving, pc_compare, greedy_bic: Algorithms 1-3) and greedy_aic,
# the best final GP of the single split. Left out to stay well under 25 minutes on 2 cores:
# subset_bic, compositional and forward_bic, whose search + evaluate cost 77, 60 and 27 s per
# repeat (both datasets) against 121 s for the four kept together.
#
# Expected cost, about 13-15 minutes on 2 cores (quiet): estimated, not measured, from the
# per-job wall times of a default-study run (benchmarks/<rule>/..., results/tables/benchmarks.md)
# and ~2.5 s of start-up per job without a benchmark file (211 jobs in all, `snakemake -n`):
#   repeat 0, like the default study without the three methods: simulate 10 s, ingest 9 s,
#     t-SNE 31 s, peers 4 s, search + evaluate 121 s, learning curves 25 s = 200 s, plus
#     41 cheap jobs (figures, tables, PCA scores) = 100 s;
#   each further repeat: search + evaluate 121 s, peers 4 s, and 16 cheap jobs (split,
#     features, 4 method tables, kernel table, comparison figure per dataset) = 40 s: 165 s;
#   summed job time 300 + 4 x 165 = 960 s; the default study's wall time is 0.8-0.9 of its
#   summed job time (400-460 s against ~505 s: the searches already use both cores).
# Measured: 14 min 20 s wall for repeats 1-4 and the tables, with repeat 0 already built by a
# default-study run (2 cores, a low-priority test run beside it), i.e. about 3.5 min per repeat.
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
  defaults: {input_transform: auto}   # as the default study
  methods:                   # the default study's settings (config/config.yaml says why no Periodic)
    halving:
      settings: {base_kernels: &bases [RBF, Matern12, Matern32, Matern52, RationalQuadratic, DotProduct, Constant]}
    pc_compare:
      settings: {base_kernels: [RBF, Matern12, Matern32, Matern52, RationalQuadratic, DotProduct]}
    greedy_bic:
      settings: {base_kernels: *bases}
    greedy_aic:
      settings: {base_kernels: *bases}

evaluate:
  seed: 0
