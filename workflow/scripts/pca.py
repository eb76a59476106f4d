"""Snakemake script: PCA fitted on the training split, applied to every split."""

import pandas as pd
from wheelgp.contract import RUN_ID, STEP
from wheelgp.io import read_json, write_csv, write_json, write_parquet
from wheelgp.logs import log_to
from wheelgp.pca import fit_pca

log = log_to(snakemake.log[0], "pca")


chosen = read_json(snakemake.input.features)
train = pd.read_parquet(snakemake.input.train)
model = fit_pca(train, chosen["features"], snakemake.params.threshold)
explained = model.explained_variance()
write_parquet(explained, snakemake.output.explained)
write_csv(explained, snakemake.output.csv)
write_csv(model.loadings(), snakemake.output.loadings)
kept = model.component_names[: model.n_components]
write_json({"features": kept, "target": chosen["target"]}, snakemake.output.features)
for name in ("train", "validation", "test"):
    frame = train if name == "train" else pd.read_parquet(getattr(snakemake.input, name))
    scores = model.transform(frame)
    scores.insert(0, STEP, frame[STEP].to_numpy())
    scores.insert(0, RUN_ID, frame[RUN_ID].to_numpy())
    scores[chosen["target"]] = frame[chosen["target"]].to_numpy()
    write_parquet(scores, getattr(snakemake.output, name), sort_by=[RUN_ID, STEP])
log.info("%d components reach %.0f%%", model.n_components, 100 * snakemake.params.threshold)
