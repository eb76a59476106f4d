"""Snakemake script: positional statistics per column (thesis Tables 3.1/3.2)."""

import pandas as pd

from wheelgp.features import positional_statistics
from wheelgp.io import markdown_table, write_csv, write_parquet, write_text
from wheelgp.logs import log_to

log = log_to(snakemake.log[0], "describe")


stats = positional_statistics(pd.read_parquet(snakemake.input.table))
write_parquet(stats, snakemake.output.table)
write_csv(stats, snakemake.output.csv)
write_text(
    f"# Positional statistics: {snakemake.params.label}\n\n" + markdown_table(stats, ".4g"),
    snakemake.output.markdown,
)
