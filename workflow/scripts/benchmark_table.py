"""Snakemake script: where the time goes, per rule, from the ``benchmark:`` files.

Expects:
    input.benchmarks  list of benchmarks/<rule>/<wildcards...>.tsv files
    output.parquet, output.csv, output.markdown
    log[0]
"""

from wheelgp.logs import log_to
from wheelgp.tables import benchmark_table, write_table_files

log = log_to(snakemake.log[0], "benchmark_table")

write_table_files(
    benchmark_table(list(snakemake.input.benchmarks)),
    snakemake.output.parquet,
    snakemake.output.csv,
    snakemake.output.markdown,
    title="Wall time and peak memory per rule",
)
