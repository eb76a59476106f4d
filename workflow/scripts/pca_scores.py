"""Snakemake script: principal-component scores of each split with the training PCA.

Expects: input.splits and output.scores, one Parquet file per split in the same order;
input.model (pca's model.json), input.features; log[0].
"""

import pandas as pd

from wheelgp.contract import RUN_ID, STEP
from wheelgp.io import read_json, write_parquet
from wheelgp.logs import log_to
from wheelgp.pca import PCAModel

log = log_to(snakemake.log[0], "pca_scores")

target = read_json(snakemake.input.features)["target"]
model = PCAModel.from_json(read_json(snakemake.input.model))
for source, dest in zip(snakemake.input.splits, snakemake.output.scores, strict=True):
    frame = pd.read_parquet(source)
    scores = model.transform(frame)
    scores.insert(0, STEP, frame[STEP].to_numpy())
    scores.insert(0, RUN_ID, frame[RUN_ID].to_numpy())
    scores[target] = frame[target].to_numpy()
    write_parquet(scores, dest, sort_by=[RUN_ID, STEP])
