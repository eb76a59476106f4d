"""Snakemake script: each method's final model's test score against training size, and the
learning curves of every method of one dataset in one figure (Figs 3.12/3.13).

Expects (rule with wildcards ``dataset`` and ``repeat``):
    input.train, input.test   split Parquet files
    input.features   JSON {"features": [...], "target": "force_x"}
    input.kernels    the search's kernel.json of each method (in the order of params.methods)
    input.fitted     evaluate's fitted JSON of each method (the final model's hyperparameters
                     and options)
    params.methods   the method names
    params.settings  config["evaluate"]["settings"] (dict)
    params.seed      config["evaluate"]["seed"] (int)
    params.label     the dataset's display name
    params.score     "fraction_of_full" (as the thesis) or "r2": the figure's score
    output.curves    one Parquet per method: dataset, method, size, seed, status, r2, rmse,
                     fraction_of_full
    output.png, output.svg   the figure
    log[0]
"""

import pandas as pd

from wheelgp.evaluate import final_model_spec, learning_curve
from wheelgp.io import read_json, write_parquet
from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.evaluation import learning_curve_figure

log = log_to(snakemake.log[0], "learning_curve")

params, inputs = snakemake.params, snakemake.input
methods = list(params.methods)
jobs = list(zip(methods, inputs.kernels, inputs.fitted, snakemake.output.curves, strict=True))
chosen = read_json(inputs.features)
# learning_curve only reads the frames (design matrices, run ids): one read serves every method
train, test = pd.read_parquet(inputs.train), pd.read_parquet(inputs.test)
curves = []
for method, kernel_file, fitted_file, curve_file in jobs:
    kernel, options, alpha = final_model_spec(read_json(kernel_file), read_json(fitted_file))
    curve = learning_curve(
        kernel,
        train,
        test,
        chosen["features"],
        chosen["target"],
        params.settings,
        options,
        params.seed,
        alpha,
    )
    curve.insert(0, "method", method)
    curve.insert(0, "dataset", snakemake.wildcards.dataset)
    write_parquet(curve, curve_file, sort_by=["size", "seed"])
    log.info("%s\n%s", method, curve.to_string(index=False))
    curves.append(pd.read_parquet(curve_file))

fig = learning_curve_figure(
    pd.concat(curves, ignore_index=True),
    f"Score vs. training size: {params.label}",
    params.score,
)
save_figure(fig, snakemake.output.png, snakemake.output.svg)
