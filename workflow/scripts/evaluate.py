"""Snakemake script: basic / found / final GP models of one method, scored on the test set.

Expects (rule with wildcards ``dataset``, ``repeat`` and ``method``):
    input.train, input.validation, input.test   split Parquet files
    input.features   JSON {"features": [...], "target": "force_x"}
    input.kernel     the search's kernel.json (KernelExpr JSON, the ``alpha`` it needed and
                     the ``input_transform`` it was fitted under)
    params.settings  config["evaluate"]["settings"] (dict)
    params.seed      config["evaluate"]["seed"] (int)
    output.metrics   Parquet: dataset, repeat, method, model, status, n_train, n_test, rmse, ...
    output.timings   Parquet: dataset, repeat, method, model, train/fit/predict seconds
    output.fitted    JSON: fitted kernels, tuning trace and choice
    output.predictions  Parquet: dataset, repeat, method, model, run_id, step, y, mean, std
    output.posterior, output.posterior_arrays   the final model's posterior (JSON + NPZ,
                     wheelgp.surrogate.posterior), what the surrogate stage deploys
    log[0]
"""

import pandas as pd

from wheelgp.evaluate import evaluate_method
from wheelgp.evaluate.intervals import predictions_frame
from wheelgp.io import read_json, write_json, write_parquet
from wheelgp.logs import log_to
from wheelgp.surrogate.posterior import write_posterior

log = log_to(snakemake.log[0], "evaluate")

chosen = read_json(snakemake.input.features)
train, validation, test = (
    pd.read_parquet(getattr(snakemake.input, s)) for s in ("train", "validation", "test")
)
kernel = read_json(snakemake.input.kernel)
results, timings, fitted, predictions, models = evaluate_method(
    kernel,
    train,
    validation,
    test,
    chosen["features"],
    chosen["target"],
    snakemake.params.settings,
    snakemake.params.seed,
    kernel.get("alpha"),
    return_predictions=True,
    input_scaling=kernel.get("input_transform", "standard"),
    return_models=True,
)
wildcards = {
    "dataset": snakemake.wildcards.dataset,
    "repeat": int(snakemake.wildcards.repeat),
    "method": snakemake.wildcards.method,
}
predicted = pd.concat(
    [predictions_frame(m, test, chosen["target"], *p, wildcards) for m, p in predictions.items()],
    ignore_index=True,
)
for frame in (results, timings):
    frame.insert(0, "method", snakemake.wildcards.method)
    frame.insert(0, "repeat", int(snakemake.wildcards.repeat))
    frame.insert(0, "dataset", snakemake.wildcards.dataset)
write_parquet(results, snakemake.output.metrics)
write_parquet(timings, snakemake.output.timings)
write_json(fitted, snakemake.output.fitted)
write_parquet(predicted, snakemake.output.predictions)
write_posterior(models["final"], snakemake.output.posterior, snakemake.output.posterior_arrays)
log.info("chosen fit options %s\n%s", fitted["chosen"], results.to_string(index=False))
log.info("timings\n%s", timings.to_string(index=False))
