"""Snakemake script: 70/20/10 split by run for one repeat; one Parquet per set, every column.

The split comes before any decision on the data: each set keeps every candidate column, and
feature selection, PCA, search and tuning read the sets (the training set, mostly) afterwards.
"""

import pandas as pd

from wheelgp.contract import RUN_ID, STEP
from wheelgp.io import write_json, write_parquet
from wheelgp.logs import log_to
from wheelgp.split import SPLITS, split_by_run

log = log_to(snakemake.log[0], "split")


table = pd.read_parquet(snakemake.input.table)
columns = list(table.columns)
assignment = split_by_run(
    table[RUN_ID],
    snakemake.params.fractions,
    snakemake.params.seed,
    where=f"datasets.{snakemake.wildcards.dataset}",
)
write_parquet(assignment, snakemake.output.assignment, sort_by=[RUN_ID])
labelled = table.merge(assignment, on=RUN_ID, validate="many_to_one")
summary = {}
for name in SPLITS:
    part = labelled.loc[labelled["split"] == name, columns]
    write_parquet(part, getattr(snakemake.output, name), sort_by=[RUN_ID, STEP])
    summary[name] = {"runs": int(part[RUN_ID].nunique()), "rows": len(part)}
write_json(summary, snakemake.output.summary)
log.info(
    "split (repeat %s, seed %d): %s", snakemake.wildcards.repeat, snakemake.params.seed, summary
)
