#!/usr/bin/env bash
# A stand-in for sbatch (snakemake-executor-plugin-cluster-generic's submit command): each
# job script runs as its own local process, detached from Snakemake, as on a cluster node.
# Prints the "job id" (the process id) that cluster-generic expects on stdout.
set -euo pipefail
jobscript="$1"
nohup bash "$jobscript" >"$jobscript.out" 2>&1 </dev/null &
echo "$!"
