"""Snakemake script: principal-component scores of one split with the training PCA."""

import pandas as pd

from wheelgp.contract import RUN_ID, STEP
from wheelgp.io import read_json, write_parquet
from wheelgp.logs import log_to
from wheelgp.pca import PCAModel

log = log_to(snakemake.log[0], "pca_scores")

target = read_json(snakemake.input.features)["target"]
model = PCAModel.from_json(read_json(snakemake.input.model))
frame = pd.read_parquet(snakemake.input.split)
scores = model.transform(frame)
scores.insert(0, STEP, frame[STEP].to_numpy())
scores.insert(0, RUN_ID, frame[RUN_ID].to_numpy())
scores[target] = frame[target].to_numpy()
write_parquet(scores, snakemake.output.scores, sort_by=[RUN_ID, STEP])
