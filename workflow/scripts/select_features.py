"""Snakemake script: choose the model inputs from the training runs and say why each column went.

Only the training split is read: the standard deviations, the correlations, every threshold
applied to them and the run-wise cross-validation that keeps one of each group of alternative
derived columns come from the training runs, so validation and test runs make no decision.
"""

import pandas as pd

from wheelgp.features import choose_alternatives, correlation_matrix, select_features
from wheelgp.io import write_csv, write_json, write_parquet
from wheelgp.logs import log_to

log = log_to(snakemake.log[0], "select_features")


train = pd.read_parquet(snakemake.input.train)
selection = select_features(
    train,
    snakemake.params.target,
    **snakemake.params.settings,
    where=f"datasets.{snakemake.wildcards.dataset}",
)
selection = choose_alternatives(train, selection, snakemake.params.alternatives)
varying = selection.reasons.loc[selection.reasons["std"] > 0, "column"].tolist()
write_json(selection.to_json(), snakemake.output.features)
write_csv(selection.reasons, snakemake.output.selection)
write_parquet(correlation_matrix(train, varying), snakemake.output.correlation)
log.info("features (from %d training rows): %s", len(train), ", ".join(selection.features))
