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
  defaults:
    input_transform: auto    # as in the default study (config/config.yaml)
  # The default study's method settings (config/config.yaml explains both choices): no Periodic
  # in the thesis methods' bases (its valid many-input form is a product of one-input factors,
  # 19-21 hyperparameters on these inputs), and a candidate budget for compositional search.
  # With the library defaults the first thesis-scale run spent over 8 minutes in its first search.
  methods:
    halving:
      settings: {base_kernels: &bases [RBF, Matern12, Matern32, Matern52, RationalQuadratic, DotProduct, Constant]}
    pc_compare:
      settings: {base_kernels: [RBF, Matern12, Matern32, Matern52, RationalQuadratic, DotProduct]}
    greedy_bic:
      settings: {base_kernels: *bases}
    forward_bic:
      settings: {base_kernels: *bases}
    greedy_aic:
      settings: {base_kernels: *bases}
    subset_bic:
      settings: {base_kernels: *bases}
    compositional:
      settings:
        max_candidates: 150
        restarts: 1
        data_fresh_start: false
