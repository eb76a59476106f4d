"""Snakemake script: choose the model inputs and say why each column went."""

import pandas as pd

from wheelgp.features import correlation_matrix, select_features
from wheelgp.io import write_csv, write_json, write_parquet
from wheelgp.logs import log_to

log = log_to(snakemake.log[0], "select_features")


table = pd.read_parquet(snakemake.input.table)
selection = select_features(table, snakemake.params.target, **snakemake.params.settings)
varying = selection.reasons.loc[selection.reasons["std"] > 0, "column"].tolist()
write_json(selection.to_json(), snakemake.output.features)
write_csv(selection.reasons, snakemake.output.selection)
write_parquet(correlation_matrix(table, varying), snakemake.output.correlation)
log.info("features: %s", ", ".join(selection.features))
