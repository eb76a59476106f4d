"""Snakemake script: learning curves of every method for one dataset (Figs 3.12/3.13).

Expects (rule with wildcard ``dataset``):
    input.curves     list of learning_curve Parquet files (one per method)
    params.label     the dataset's display name
    params.score     optional: "fraction_of_full" (default, as the thesis) or "r2"
    output.png, output.svg
    log[0]
"""

import pandas as pd

from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.evaluation import learning_curve_figure

log = log_to(snakemake.log[0], "plot_learning_curves")

curves = pd.concat([pd.read_parquet(p) for p in snakemake.input.curves], ignore_index=True)
score = getattr(snakemake.params, "score", "fraction_of_full")
fig = learning_curve_figure(curves, f"Score vs. training size: {snakemake.params.label}", score)
save_figure(fig, snakemake.output.png, snakemake.output.svg)
