# The default study over 5 seeded splits by run instead of one (an overlay over config/config.yaml):
#   snakemake -j2 --configfile config/repeated.yaml
# Repeat 0 is the default study's split (split.seed 42); repeats 1-4 use seeds derived from it.
# Each repeat runs its own feature selection, search, tuning and evaluation; the per-repeat
# tables are results/repeated/tables/repeat_<r>/, their mean and spread
# results/repeated/tables/overall.md.
#
# Methods: the thesis's three (halving, pc_compare, greedy_bic: Algorithms 1-3), greedy_aic
# (the best final GP of the first single split) and compositional (the project's own search,
# with the default study's budget). Left out to save time: subset_bic and forward_bic, whose
# search + evaluate cost 77 and 27 s per repeat (both datasets).
#
# Cost (2 cores): with the four other methods alone, 14 min 20 s wall for repeats 1-4 and the
# tables, repeat 0 already built (about 3.5 min per repeat, measured with
# a low-priority test run beside it). With compositional added (about 60 s more per repeat):
# 24 min 24 s for repeats 1-4 and the tables after a default-study run, measured with the full
# test suite running beside it for its first 17 minutes; expect about 19-20 min quiet.
# The seeds of search and evaluation stay fixed; only the split changes between repeats.

study: repeated

split:
  repeats: 5

search:
  methods:                   # the default study's methods less these two (see above)
    subset_bic: null
    forward_bic: null

multifidelity:
  pairs: []                  # the curve is the default study's (repeat 0)
