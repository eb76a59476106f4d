# wheelgp default study: simulated TerRA-like and SCM-like runs, every thesis stage.
# Every key is explained in config/README.md; the schema with all defaults is
# workflow/schemas/config.schema.yaml (an unknown key is an error). Every other study file is
# an overlay over this one (config/README.md, "Studies").

study: default               # results/default/, data/simulated/default/

datasets:
  terra:
    label: TerRA-like (low fidelity)
    simulate:
      fidelity: terra        # one-point Bekker/Wong-Reece model, vectorised over runs
      runs: 200              # the thesis used 500 per fidelity (config/thesis.yaml)
      seed: 1                # same seed as scm: run i of both datasets shares its scenario
      soil_mode: narrow      # one nominal simulant +-5 % (wide: the full parameter ranges)
  scm:
    label: SCM-like (medium fidelity)
    simulate:
      fidelity: scm          # soil-node grid with ruts and bulldozing
      runs: 80               # fewer medium-fidelity runs than low-fidelity, as in the thesis
      seed: 1
      soil_mode: narrow

target: force_x              # traction force, the thesis's target

ingest:
  on_error: fail             # or quarantine: skip bad runs and list them in the ingest report

features:
  near_zero_std: 0.005       # drop columns with std <= this (the thesis: std rounding to 0.00)
  # leak_columns unset: every force and torque but the target (TerRA's torque_y = -0.125 force_x)

split:                       # by run, seeded; proportions exact to the run
  train: 0.7
  validation: 0.2
  test: 0.1
  seed: 42

pca:
  variance_threshold: 0.8    # components kept (thesis section 3.5.2: 80 %)

eda:
  tsne_sample: 1000          # training rows embedded by t-SNE (perplexity 40, 1000 iterations)

model:
  inputs: features           # GP inputs: the filtered features, or `pca` for the kept components

search:
  seed: 0
  defaults:                  # input_transform auto: standard or rank-Gauss inputs, whichever gives
    input_transform: auto    # the plain SE-ARD GP the lower validation NLPD (info.json, kernels table)
    n_jobs: 1                # one process per search: with -j2 two jobs share the cores (config/README.md)
  # Periodic is left out of the thesis methods' bases in this study. On several inputs the only
  # valid periodic summand is a product of one-input factors (ExpSineSquared on the Euclidean
  # distance is not positive semi-definite, docs/search.md): on these 9-10 inputs that is
  # 19-21 hyperparameters, which took about 80 % of greedy_bic's search time (terra: 30 s of
  # CPU for the start model alone, against 6 s without it) and which the first backward step
  # removed anyway. Compositional search keeps Periodic on single inputs.
  methods:                   # name: {algorithm: <wheelgp.search.METHODS>, settings: {...}}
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
    compositional:           # a cost budget for this study's 2-core time limit (about
      settings:              # 30 s per dataset; the library default is 300 candidates)
        max_candidates: 150
        restarts: 1
        data_fresh_start: false

evaluate:
  seed: 0
  settings: {}

multifidelity:               # TerRA-like runs inform the SCM-like model (config/README.md)
  pairs:
    - {low: terra, high: scm}  # same scenario seed: run i of both is one scenario
  high_runs: [5, 10, 20]     # reduced curve (time budget); config/multifidelity.yaml has the full one
  seeds: 2                   # subset draws per size
  train_subsample: 300       # GP rows per fit (exact GPs are cubic in it)
  nargp_samples: 16          # Monte Carlo draws of the low-fidelity posterior per NARGP prediction
