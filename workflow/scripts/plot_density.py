"""Snakemake script: density of every varying column, grouped by quantity (Figs 3.2/3.7)."""

import pandas as pd

from wheelgp.contract import RUN_ID, STEP
from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.eda import density_figure

log = log_to(snakemake.log[0], "plot_density")

table = pd.read_parquet(snakemake.input.table)
columns = [c for c in table.columns if c not in (RUN_ID, STEP) and table[c].std() > 0]
fig = density_figure(
    table,
    columns,
    f"Densities: {snakemake.params.label}",
    snakemake.params.sample,
    snakemake.params.seed,
)
save_figure(fig, snakemake.output.png, snakemake.output.svg)
