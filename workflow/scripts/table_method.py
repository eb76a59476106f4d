"""Snakemake script: one method's basic/found/final RMSE, MAE and time (Tables 3.3-3.8).

Expects (rule with wildcards ``dataset`` and ``method``):
    input.metrics, input.timings   evaluate's Parquet outputs
    params.label     the dataset's display name
    output.parquet, output.csv, output.markdown
    log[0]
"""

import pandas as pd

from wheelgp.logs import log_to
from wheelgp.tables import method_table, write_table_files

log = log_to(snakemake.log[0], "table_method")

table = method_table(
    pd.read_parquet(snakemake.input.metrics), pd.read_parquet(snakemake.input.timings)
)
write_table_files(
    table,
    snakemake.output.parquet,
    snakemake.output.csv,
    snakemake.output.markdown,
    title=f"{snakemake.wildcards.method} on {snakemake.params.label}: test set",
)
