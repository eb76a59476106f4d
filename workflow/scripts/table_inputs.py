"""Snakemake script: derived vs thesis inputs, every dataset, one table."""

import pandas as pd

from wheelgp.evaluate.inputs import inputs_markdown_frame
from wheelgp.logs import log_to
from wheelgp.tables import write_table_files

log = log_to(snakemake.log[0], "table_inputs")

table = pd.concat([pd.read_parquet(p) for p in snakemake.input.metrics], ignore_index=True)
inputs = table[["dataset", "inputs", "features"]].drop_duplicates()
footer = (
    "Every value is on all test rows; brackets hold its 95 % by-run bootstrap interval (whole"
    " test runs resampled). derived - thesis: the paired difference, on the same resampled"
    " runs; `derived_better` is yes only when the RMSE and NLPD"
    " intervals both lie below zero. best_search: the method whose final model had the lowest"
    " validation RMSE, on the derived inputs only. Inputs used:\n\n"
    + "\n".join(f"* {r.dataset}, {r.inputs}: {r.features}" for r in inputs.itertuples())
)
table = table.drop(columns=["features"])
write_table_files(
    table,
    snakemake.output.parquet,
    snakemake.output.csv,
    snakemake.output.markdown,
    title="Derived inputs against the thesis's inputs (test set)",
    footer=footer,
    display=inputs_markdown_frame(table),
)
log.info("\n%s", table.to_string(index=False))
