# A few runs per dataset, tiny search budgets: CI and a first look (well under a minute).
#   snakemake -j2 --configfile config/smoke.yaml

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
  defaults: {}
  methods:
    halving: {}
    greedy_bic: {}

evaluate:
  settings: {}
