"""Snakemake script: seeded t-SNE of the training features in 2-D or 3-D (Figs 3.5/3.10)."""

import pandas as pd

from wheelgp.io import read_json
from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.eda import sample_rows, tsne_embedding, tsne_figure

log = log_to(snakemake.log[0], "plot_tsne")


params = snakemake.params
chosen = read_json(snakemake.input.features)
train = pd.read_parquet(snakemake.input.train)
sample = sample_rows(train, params.sample, params.seed)
dims = int(snakemake.wildcards.dims)
embedding = tsne_embedding(
    sample[chosen["features"]].to_numpy(float),
    dims,
    params.perplexity,
    params.max_iter,
    params.seed,
)
title = f"t-SNE {dims}-D of {len(sample)} training rows: {params.label}"
fig = tsne_figure(embedding, sample[chosen["target"]].to_numpy(), chosen["target"], title)
save_figure(fig, snakemake.output.png, snakemake.output.svg)
