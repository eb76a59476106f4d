# The full multi-fidelity curve, as an overlay on the default study:
#   snakemake -j2 --configfile config/config.yaml config/multifidelity.yaml
# (Snakemake merges the two files, this one last). After a default run only the
# multi-fidelity jobs rerun: 5, 10, 20, 40 and all SCM-like training runs, 3 seeds,
# 600 GP rows per fit, 32 NARGP draws.

multifidelity:
  pairs:
    - {low: terra, high: scm}
  high_runs: [5, 10, 20, 40, all]
  seeds: 3
  train_subsample: 600
  nargp_samples: 32
