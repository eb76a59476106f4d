"""Snakemake script: comparison (RMSE, NLPD with intervals) and calibration figures of a dataset.

Expects (rule with wildcard ``dataset``):
    input.overall      table_overall's Parquet output
    input.calibration  table_overall's calibration Parquet output
    params.label       the dataset's display name
    output.png, output.svg                           the comparison figure
    output.calibration_png, output.calibration_svg   the calibration figure
    log[0]
"""

import pandas as pd

from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.evaluation import calibration_figure, comparison_figure

log = log_to(snakemake.log[0], "plot_comparison")

dataset, label = snakemake.wildcards.dataset, snakemake.params.label
fig = comparison_figure(
    pd.read_parquet(snakemake.input.overall),
    dataset,
    f"{label}: final models and peers on the test set (95 % by-run intervals)",
)
save_figure(fig, snakemake.output.png, snakemake.output.svg)
fig = calibration_figure(
    pd.read_parquet(snakemake.input.calibration),
    dataset,
    f"{label}: coverage of the central predictive intervals on the test runs",
)
save_figure(fig, snakemake.output.calibration_png, snakemake.output.calibration_svg)
