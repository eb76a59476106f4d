"""Snakemake script: gradient-boosted trees and ridge regression scored on the test set.

Expects (rule with wildcards ``dataset`` and ``repeat``):
    input.train, input.validation, input.test   split Parquet files
    input.features   JSON {"features": [...], "target": "force_x"}
    params.settings  config["evaluate"]["settings"] (dict)
    params.seed      config["evaluate"]["seed"] (int)
    output.metrics   Parquet: dataset, repeat, model, status, n_train, n_test, rmse, ...
    output.timings   Parquet: dataset, repeat, model, train/fit/predict seconds
    output.fitted    JSON: estimators and their validation residual std
    log[0]
"""

import pandas as pd

from wheelgp.evaluate import evaluate_peers
from wheelgp.io import read_json, write_json, write_parquet
from wheelgp.logs import log_to

log = log_to(snakemake.log[0], "evaluate_peers")

chosen = read_json(snakemake.input.features)
train, validation, test = (
    pd.read_parquet(getattr(snakemake.input, s)) for s in ("train", "validation", "test")
)
results, timings, fitted = evaluate_peers(
    train,
    validation,
    test,
    chosen["features"],
    chosen["target"],
    snakemake.params.settings,
    snakemake.params.seed,
)
for frame in (results, timings):
    frame.insert(0, "repeat", int(snakemake.wildcards.repeat))
    frame.insert(0, "dataset", snakemake.wildcards.dataset)
write_parquet(results, snakemake.output.metrics)
write_parquet(timings, snakemake.output.timings)
write_json(fitted, snakemake.output.fitted)
log.info("\n%s", results.to_string(index=False))
