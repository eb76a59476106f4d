"""Snakemake script: PCA of the standardised features, fitted on the training split, and the
principal-component scores of every split.

Expects:
    input.splits, output.scores   one Parquet file per split, in the order of params.splits
    input.features                the chosen features
    params.splits, params.threshold
    output.model, output.explained, output.csv, output.loadings, output.features
    log[0]
"""

import pandas as pd

from wheelgp.contract import RUN_ID, STEP
from wheelgp.io import read_json, write_csv, write_json, write_parquet
from wheelgp.logs import log_to
from wheelgp.pca import fit_pca

log = log_to(snakemake.log[0], "pca")

params = snakemake.params
chosen = read_json(snakemake.input.features)
target = chosen["target"]
splits = {
    name: pd.read_parquet(path)
    for name, path in zip(params.splits, snakemake.input.splits, strict=True)
}
model = fit_pca(splits["train"], chosen["features"], params.threshold)
explained = model.explained_variance()
write_json(model.to_json(), snakemake.output.model)
write_parquet(explained, snakemake.output.explained)
write_csv(explained, snakemake.output.csv)
write_csv(model.loadings(), snakemake.output.loadings)
kept = model.component_names[: model.n_components]
write_json({"features": kept, "target": target}, snakemake.output.features)
for frame, dest in zip(splits.values(), snakemake.output.scores, strict=True):
    scores = model.transform(frame)
    scores.insert(0, STEP, frame[STEP].to_numpy())
    scores.insert(0, RUN_ID, frame[RUN_ID].to_numpy())
    scores[target] = frame[target].to_numpy()
    write_parquet(scores, dest, sort_by=[RUN_ID, STEP])
log.info("%d components reach %.0f%%", model.n_components, 100 * params.threshold)
