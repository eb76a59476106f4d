# The full multi-fidelity curve, an overlay over the default study (config/config.yaml):
#   snakemake -j2 --configfile config/multifidelity.yaml
# The default study's data and methods in a study of its own (results/multifidelity/), with
# the curve at 5, 10, 20, 40 and all SCM-like training runs, 3 seeds, 600 GP rows per fit,
# 32 NARGP draws.

study: multifidelity

multifidelity:
  pairs:
    - {low: terra, high: scm}
  high_runs: [5, 10, 20, 40, all]
  seeds: 3
  train_subsample: 600
  nargp_samples: 32
