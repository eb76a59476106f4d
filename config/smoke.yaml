# A few runs per dataset and small GP budgets: CI and a first look (about a minute on 2 cores).
#   snakemake -j2 --configfile config/smoke.yaml
# The numbers it produces mean little (one test run per dataset); it checks that every
# stage runs and that outputs are wired together. An overlay over config/config.yaml: its own
# datasets, one method, small budgets.

study: smoke

datasets:
  terra:
    label: TerRA-like (smoke)
    simulate: {fidelity: terra, runs: 10, seed: 1}
  scm:
    label: SCM-like (smoke)
    simulate: {fidelity: scm, runs: 6, seed: 1}

eda:
  density_sample: 2000
  tsne_sample: 150
  tsne_max_iter: 250

search:
  defaults:
    subsample: 150
    max_iter: 50
    input_transform: standard  # no transform probe: two fewer fits per search
  methods:                   # one method keeps the job count (and start-up cost) down;
    greedy_bic:              # every method has its own unit tests
      settings: {base_kernels: [RBF, Matern52, DotProduct]}
    halving: null
    pc_compare: null
    forward_bic: null
    greedy_aic: null
    subset_bic: null
    compositional: null

evaluate:
  settings:
    train_subsample: 150
    tuning: {n_restarts: [0], input_scaling: [standard]}
    learning_curve: {sizes: [20, 50, 100], seeds: 2, sparse_sizes: []}
    sparse: {exact_row_limit: 500, inducing: 32}   # exercises the sparse path at little cost
    peers:                   # a two-point HGB grid and no SE-ARD restarts: same code, less time
      hgb_max_iter: 100
      hgb_grid: {max_leaf_nodes: [15, 31]}
      se_ard_restarts: 0
  compare_inputs: false      # three more jobs; tests/test_evaluate_inputs.py covers the library

multifidelity:               # one tiny curve: checks the stage's wiring
  pairs: [{low: terra, high: scm}]
  high_runs: [2, all]
  seeds: 1
  train_subsample: 100
  nargp_samples: 4
  n_bootstrap: 200

features:                    # two shear-memory alternatives instead of six: the choice still runs
  derived: {relaxation_length: [0.05], mobilised_slip: false}
