# The thesis's scale: 500 simulated runs per fidelity (section 3.4.1). Expect tens of minutes.
#   snakemake -j2 --configfile config/thesis.yaml
# About 52,800 training rows per dataset: the basic/found/final GP models are sparse GPs on
# every one of them (evaluate.settings.sparse, default exact_row_limit 2000), started from
# the exact fits on the 600-row subsample.

datasets:
  terra:
    label: TerRA-like (low fidelity)
    simulate: {fidelity: terra, runs: 500, seed: 1}
  scm:
    label: SCM-like (medium fidelity)
    simulate: {fidelity: scm, runs: 500, seed: 1}

eda:
  tsne_sample: 2000

search:
  seed: 0
  # The default study's methods, with their library defaults (config/config.yaml says why).
  # The thesis methods' bases leave Periodic out and compositional search has a candidate
  # budget; with Periodic and 300 candidates the first thesis-scale run spent over 8 minutes
  # in its first search.
  methods: {halving: {}, pc_compare: {}, greedy_bic: {}, forward_bic: {}, greedy_aic: {}, subset_bic: {}, compositional: {}}
