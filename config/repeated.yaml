# The default study over 5 seeded splits by run instead of one (an overlay over config/config.yaml):
#   snakemake -j2 --configfile config/repeated.yaml
# Repeat 0 is the default study's split (split.seed 42); repeats 1-4 use seeds derived from it.
# Each repeat runs its own feature selection, search, tuning and evaluation; the per-repeat
# tables are results/repeated/tables/repeat_<r>/, their mean and spread
# results/repeated/tables/overall.md.
#
# Methods: the thesis's three (halving, pc_compare, greedy_bic: Algorithms 1-3), greedy_aic
# and compositional (the project's own search, with the default study's budget). Left out
# to save time: subset_bic and forward_bic, the two slowest of the others to search.
#
# Its data are simulated afresh under data/simulated/repeated/. Cost: README's table of
# studies; every job's wall time and memory are in results/repeated/benchmarks/. The seeds of search and evaluation stay fixed; only the
# split changes between repeats.

study: repeated

split:
  repeats: 5

search:
  methods:                   # the default study's methods less these two (see above)
    subset_bic: null
    forward_bic: null

multifidelity:
  pairs: []                  # the curve is the default study's (repeat 0)
