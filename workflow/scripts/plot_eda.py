"""Snakemake script: the cheap exploratory figures of one split repeat: the correlation
heatmap of the varying columns (Figs 3.3/3.8), the target density on the training and
validation runs (Figs 3.4/3.9) and the explained variance per principal component on a log
axis (Figs 3.6/3.11).

Expects (rule with wildcards ``dataset`` and ``repeat``):
    input.correlation   select_features' correlation matrix
    input.train, input.validation, input.features   the split and the chosen features
    input.explained     pca's explained variance
    params.label, params.threshold   display name; the PCA's variance threshold
    output.<figure>_png, output.<figure>_svg for correlation, target_density, scree
    log[0]
"""

import pandas as pd

from wheelgp.io import read_json
from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.eda import correlation_figure, scree_figure, target_density_figure

log = log_to(snakemake.log[0], "plot_eda")

inputs, output, label = snakemake.input, snakemake.output, snakemake.params.label

fig = correlation_figure(pd.read_parquet(inputs.correlation), f"Correlation: {label}")
save_figure(fig, output.correlation_png, output.correlation_svg)

target = read_json(inputs.features)["target"]
splits = {
    name: pd.read_parquet(getattr(inputs, name), columns=[target])[target]
    for name in ("train", "validation")
}
fig = target_density_figure(splits, target, f"Target density: {label}")
save_figure(fig, output.target_density_png, output.target_density_svg)

fig = scree_figure(pd.read_parquet(inputs.explained), snakemake.params.threshold, f"PCA: {label}")
save_figure(fig, output.scree_png, output.scree_svg)
