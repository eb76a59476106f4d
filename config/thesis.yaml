# The thesis's scale: 500 simulated runs per fidelity (section 3.4.1). Expect tens of minutes.
#   snakemake -j2 --configfile config/thesis.yaml
# An overlay over config/config.yaml: the default study's methods and settings (config/config.yaml
# explains them: no Periodic in the thesis methods' bases, a candidate budget for compositional
# search), with more runs. About 52,800 training rows per dataset: the basic/found/final GP
# models are sparse GPs on every one of them (evaluate.settings.sparse, default exact_row_limit
# 2000), started from the exact fits on the 600-row subsample.

study: thesis

datasets:
  terra:
    label: TerRA-like (low fidelity)
    simulate: {fidelity: terra, runs: 500, seed: 1}
  scm:
    label: SCM-like (medium fidelity)
    simulate: {fidelity: scm, runs: 500, seed: 1}

eda:
  tsne_sample: 2000

multifidelity:
  pairs: []                  # the default study's curve is not part of the thesis's scale

evaluate:
  settings:
    sparse:                  # with ~52,800 rows a denser sparse posterior helps some data and not
      inducing_choices: [512, 1024]   # others: the validation runs choose m per model
