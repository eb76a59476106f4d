"""Snakemake script: one method's basic/found/final RMSE, MAE and time (Tables 3.3-3.8).

Expects (rule with wildcards ``dataset`` and ``method``):
    input.metrics, input.timings   evaluate's Parquet outputs
    input.fitted     evaluate's fitted.json (each model's kernel structure)
    params.label     the dataset's display name
    output.parquet, output.csv, output.markdown    the metrics (reproducible)
    output.times_csv, output.times_markdown        the training times (wall clock)
    log[0]
"""

import pandas as pd

from wheelgp.io import markdown_table, read_json, write_csv, write_text
from wheelgp.logs import log_to
from wheelgp.tables import method_table, method_timings, write_table_files

log = log_to(snakemake.log[0], "table_method")

title = f"{snakemake.wildcards.method} on {snakemake.params.label}"
write_table_files(
    method_table(
        pd.read_parquet(snakemake.input.metrics),
        read_json(snakemake.input.fitted).get("structures"),
    ),
    snakemake.output.parquet,
    snakemake.output.csv,
    snakemake.output.markdown,
    title=f"{title}: test set",
)
times = method_timings(pd.read_parquet(snakemake.input.timings))
write_csv(times, snakemake.output.times_csv)
write_text(
    f"# {title}: training time (wall clock, changes between runs)\n\n"
    + markdown_table(times, floatfmt=".3g"),
    snakemake.output.times_markdown,
)
