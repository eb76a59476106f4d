"""Snakemake script: target density on the training and validation runs (Figs 3.4/3.9)."""

import pandas as pd

from wheelgp.io import read_json
from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.eda import target_density_figure

log = log_to(snakemake.log[0], "plot_target_density")

target = read_json(snakemake.input.features)["target"]
splits = {
    name: pd.read_parquet(getattr(snakemake.input, name), columns=[target])[target]
    for name in ("train", "validation")
}
fig = target_density_figure(splits, target, f"Target density: {snakemake.params.label}")
save_figure(fig, snakemake.output.png, snakemake.output.svg)
