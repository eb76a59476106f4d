"""Snakemake script: seeded t-SNE of the training features in 2-D and 3-D (Figs 3.5/3.10).

Expects (rule with wildcards ``dataset`` and ``repeat``):
    input.train, input.features   the training split and the chosen features
    params.dims      the embeddings' dimensions, in the order of output.png and output.svg
    params.label, params.sample, params.perplexity, params.max_iter, params.seed
    output.png, output.svg   one figure per dimension
    log[0]
"""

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
figures = zip(params.dims, snakemake.output.png, snakemake.output.svg, strict=True)
for dims, png, svg in figures:
    embedding = tsne_embedding(
        sample[chosen["features"]].to_numpy(float),
        int(dims),
        params.perplexity,
        params.max_iter,
        params.seed,
    )
    title = f"t-SNE {dims}-D of {len(sample)} training rows: {params.label}"
    fig = tsne_figure(embedding, sample[chosen["target"]].to_numpy(), chosen["target"], title)
    save_figure(fig, png, svg)
