# SLURM workflow profile for snakemake-executor-plugin-slurm (see docs/usage.md, "On a cluster").
# Generated from measured benchmarks by
#   python -m wheelgp.cluster workflow/profiles/slurm-thesis/benchmarks --mem-margin 1.5 --time-scale 3
# Do not edit the numbers by hand: rerun the command on your own benchmarks/.
# Account and partition are site-specific: regenerate with --account/--partition (a
# --default-resources on the command line would replace the defaults below, not add to them).
# from 47 benchmark files
executor: slurm
jobs: 100
latency-wait: 60
default-resources:
  mem_mb: 2048
  runtime: 15
set-threads:
  simulate_terra: 2
set-resources:
  compare_inputs:
    mem_mb: 6400
    runtime: 7
  derive:
    mem_mb: 1024
    runtime: 5
  evaluate:
    mem_mb: 10752
    runtime: 6
  evaluate_peers:
    mem_mb: 1280
    runtime: 6
  ingest:
    mem_mb: 1024
    runtime: 5
  learning_curve:
    mem_mb: 1792
    runtime: 5
  plot_tsne:
    mem_mb: 1024
    runtime: 5
  search:
    mem_mb: 1536
    runtime: 7
  select_features:
    mem_mb: 1024
    runtime: 5
  simulate_scm:
    mem_mb: 1024
    runtime: 5
  simulate_terra:
    mem_mb: 1024
    runtime: 5
  surrogate:
    mem_mb: 1024
    runtime: 5
  table_overall:
    mem_mb: 1024
    runtime: 5
