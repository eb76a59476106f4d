# The workflow's own Snakemake settings, used by every `snakemake` started in this checkout
# (Snakemake reads profiles/default/ next to the Snakefile; `--workflow-profile none` skips
# it, and `--workflow-profile workflow/profiles/slurm` replaces it on a cluster).
#
# The greedy scheduler: Snakemake's default ILP scheduler solves a linear program with an
# external CBC process at every scheduling round, which on a 2-core machine takes CPU from
# the jobs. Jobs here need one core each (multi-process jobs declare their threads), so
# the greedy choice packs the cores as well. The order of jobs never changes a result.
scheduler: greedy
