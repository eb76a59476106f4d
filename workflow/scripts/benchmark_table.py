"""Snakemake script: where the time goes, per rule, from the ``benchmark:`` files.

Expects:
    input.benchmarks  list of benchmarks/<rule>/<wildcards...>.tsv files
    output.parquet, output.csv, output.markdown
    log[0]
"""

from wheelgp.io import markdown_table
from wheelgp.logs import log_to
from wheelgp.tables import benchmark_table, write_table_files
from wheelgp.tables.benchmarks import benchmark_jobs

log = log_to(snakemake.log[0], "benchmark_table")

paths = list(snakemake.input.benchmarks)
jobs = markdown_table(benchmark_jobs(paths), floatfmt=".4g")
write_table_files(
    benchmark_table(paths),
    snakemake.output.parquet,
    snakemake.output.csv,
    snakemake.output.markdown,
    title="Wall time and peak memory per rule",
    footer=f"## Every job, largest peak memory first\n\n{jobs}",
)
