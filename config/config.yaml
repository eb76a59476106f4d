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
  # Every method with its library defaults (workflow/schemas/config.schema.yaml lists each
  # method's settings): the input transform `auto` (standard or rank-Gauss inputs, whichever
  # gives the plain SE-ARD GP the lower validation NLPD), one worker process per search (with
  # -j2 two jobs share the cores), no Periodic in the thesis methods' bases (its valid
  # many-input form is a product of one-input factors, 19-21 hyperparameters on these inputs)
  # and compositional's budget of 150 candidates (about 30 s per dataset on 2 cores).
  methods: {halving: {}, pc_compare: {}, greedy_bic: {}, forward_bic: {}, greedy_aic: {}, subset_bic: {}, compositional: {}}

evaluate:
  seed: 0
  settings: {}

multifidelity:               # TerRA-like runs inform the SCM-like model (config/README.md)
  pairs:                     # the default curve: 5, 10, 20 high-fidelity runs, 2 seeds, 300 GP
    - {low: terra, high: scm}  # rows, 16 NARGP draws; config/multifidelity.yaml has the full one
