"""Snakemake script: the final model's test score against training size (Figs 3.12/3.13).

Expects (rule with wildcards ``dataset`` and ``method``):
    input.train, input.test   split Parquet files
    input.features   JSON {"features": [...], "target": "force_x"}
    input.kernel     the search's kernel.json
    input.fitted     evaluate's fitted JSON (the final model's hyperparameters and options)
    params.settings  config["evaluate"]["settings"] (dict)
    params.seed      config["evaluate"]["seed"] (int)
    output.curve     Parquet: dataset, method, size, seed, status, r2, rmse, fraction_of_full
    log[0]
"""

import pandas as pd

from wheelgp.evaluate import final_model_spec, learning_curve
from wheelgp.io import read_json, write_parquet
from wheelgp.logs import log_to

log = log_to(snakemake.log[0], "learning_curve")

chosen = read_json(snakemake.input.features)
kernel, options, alpha = final_model_spec(
    read_json(snakemake.input.kernel), read_json(snakemake.input.fitted)
)
curve = learning_curve(
    kernel,
    pd.read_parquet(snakemake.input.train),
    pd.read_parquet(snakemake.input.test),
    chosen["features"],
    chosen["target"],
    snakemake.params.settings,
    options,
    snakemake.params.seed,
    alpha,
)
curve.insert(0, "method", snakemake.wildcards.method)
curve.insert(0, "dataset", snakemake.wildcards.dataset)
write_parquet(curve, snakemake.output.curve, sort_by=["size", "seed"])
log.info("\n%s", curve.to_string(index=False))
