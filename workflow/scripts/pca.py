"""Snakemake script: PCA of the standardised features, fitted on the training split."""

import pandas as pd

from wheelgp.io import read_json, write_csv, write_json, write_parquet
from wheelgp.logs import log_to
from wheelgp.pca import fit_pca

log = log_to(snakemake.log[0], "pca")

chosen = read_json(snakemake.input.features)
model = fit_pca(
    pd.read_parquet(snakemake.input.train), chosen["features"], snakemake.params.threshold
)
explained = model.explained_variance()
write_json(model.to_json(), snakemake.output.model)
write_parquet(explained, snakemake.output.explained)
write_csv(explained, snakemake.output.csv)
write_csv(model.loadings(), snakemake.output.loadings)
kept = model.component_names[: model.n_components]
write_json({"features": kept, "target": chosen["target"]}, snakemake.output.features)
log.info("%d components reach %.0f%%", model.n_components, 100 * snakemake.params.threshold)
