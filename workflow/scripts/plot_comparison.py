"""Snakemake script: test RMSE and NLPD of methods and peers for one dataset.

Expects (rule with wildcard ``dataset``):
    input.overall    table_overall's Parquet output
    params.label     the dataset's display name
    output.png, output.svg
    log[0]
"""

import pandas as pd

from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.evaluation import comparison_figure

log = log_to(snakemake.log[0], "plot_comparison")

fig = comparison_figure(
    pd.read_parquet(snakemake.input.overall),
    snakemake.wildcards.dataset,
    f"{snakemake.params.label}: final models and peers on the test set",
)
save_figure(fig, snakemake.output.png, snakemake.output.svg)
