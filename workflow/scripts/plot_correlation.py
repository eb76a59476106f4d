"""Snakemake script: correlation heatmap of the varying columns (Figs 3.3/3.8)."""

import pandas as pd

from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.eda import correlation_figure

log = log_to(snakemake.log[0], "plot_correlation")

corr = pd.read_parquet(snakemake.input.correlation)
fig = correlation_figure(corr, f"Correlation: {snakemake.params.label}")
save_figure(fig, snakemake.output.png, snakemake.output.svg)
