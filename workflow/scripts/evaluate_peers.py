"""Snakemake script: the peers (trees, ridge, plain SE-ARD GP) scored on the test set.

Expects (rule with wildcards ``dataset`` and ``repeat``):
    input.train, input.validation, input.test   split Parquet files
    input.features   JSON {"features": [...], "target": "force_x"}
    params.settings  config["evaluate"]["settings"] (dict)
    params.seed      config["evaluate"]["seed"] (int)
    output.metrics   Parquet: dataset, repeat, model, status, n_train, n_test, rmse, ...
    output.timings   Parquet: dataset, repeat, model, train/fit/predict seconds
    output.fitted    JSON: estimators, their chosen settings and validation residual std
    output.predictions  Parquet: dataset, repeat, model, run_id, step, y, mean, std
    output.runs      Parquet: each test run's regime (rows, target spread, angular velocity spread)
    output.posterior, output.posterior_arrays   the SE-ARD GP's posterior (JSON + NPZ)
    log[0]
"""

import pandas as pd

from wheelgp.evaluate import evaluate_peers
from wheelgp.evaluate.intervals import predictions_frame
from wheelgp.evaluate.runs import run_regimes
from wheelgp.io import read_json, write_json, write_parquet
from wheelgp.logs import log_to
from wheelgp.surrogate.posterior import write_posterior

log = log_to(snakemake.log[0], "evaluate_peers")

chosen = read_json(snakemake.input.features)
train, validation, test = (
    pd.read_parquet(getattr(snakemake.input, s)) for s in ("train", "validation", "test")
)
results, timings, fitted, predictions, models = evaluate_peers(
    train,
    validation,
    test,
    chosen["features"],
    chosen["target"],
    snakemake.params.settings,
    snakemake.params.seed,
    return_predictions=True,
    return_models=True,
)
wildcards = {"dataset": snakemake.wildcards.dataset, "repeat": int(snakemake.wildcards.repeat)}
predicted = pd.concat(
    [predictions_frame(m, test, chosen["target"], *p, wildcards) for m, p in predictions.items()],
    ignore_index=True,
)
regimes = run_regimes(test, chosen["target"], chosen["features"])
regimes.insert(0, "repeat", int(snakemake.wildcards.repeat))
regimes.insert(0, "dataset", snakemake.wildcards.dataset)
for frame in (results, timings):
    frame.insert(0, "repeat", int(snakemake.wildcards.repeat))
    frame.insert(0, "dataset", snakemake.wildcards.dataset)
write_parquet(results, snakemake.output.metrics)
write_parquet(timings, snakemake.output.timings)
write_json(fitted, snakemake.output.fitted)
write_parquet(predicted, snakemake.output.predictions)
write_parquet(regimes, snakemake.output.runs)
se_ard = models.get("se_ard")
write_posterior(
    se_ard.estimator if se_ard is not None else None,
    snakemake.output.posterior,
    snakemake.output.posterior_arrays,
)
log.info("\n%s", results.to_string(index=False))
