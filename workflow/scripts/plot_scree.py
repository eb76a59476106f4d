"""Snakemake script: explained variance per principal component, log axis (Figs 3.6/3.11)."""

import pandas as pd

from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.eda import scree_figure

log = log_to(snakemake.log[0], "plot_scree")

explained = pd.read_parquet(snakemake.input.explained)
fig = scree_figure(explained, snakemake.params.threshold, f"PCA: {snakemake.params.label}")
save_figure(fig, snakemake.output.png, snakemake.output.svg)
