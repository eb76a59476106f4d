"""Snakemake script: the whole dataset described: positional statistics per column (thesis
Tables 3.1/3.2), the density of every varying column (Figs 3.2/3.7) and, where the dataset
has height maps, the height map under the wheel at mid-run of the first run (Fig 3.1).

Expects (rule with wildcard ``dataset``):
    input.table                  ingest's table
    input.height_maps            ingest's height maps (rule describe; not describe_table)
    params.label, params.sample, params.seed   display name; density sample size and seed
    output.table, output.csv, output.markdown  the statistics
    output.density_png, output.density_svg     the densities
    output.height_map_png, output.height_map_svg   the height map (with input.height_maps)
    log[0]
"""

import pandas as pd

from wheelgp.contract import HEIGHT_MAP_LIST_COLUMN, RUN_ID, STEP
from wheelgp.features import positional_statistics
from wheelgp.io import markdown_table, write_csv, write_parquet, write_text
from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.eda import density_figure, height_map_figure

log = log_to(snakemake.log[0], "describe")

params, output = snakemake.params, snakemake.output
table = pd.read_parquet(snakemake.input.table)
stats = positional_statistics(table)
write_parquet(stats, output.table)
write_csv(stats, output.csv)
write_text(
    f"# Positional statistics: {params.label}\n\n" + markdown_table(stats, ".4g"),
    output.markdown,
)

columns = [c for c in table.columns if c not in (RUN_ID, STEP) and table[c].std() > 0]
fig = density_figure(table, columns, f"Densities: {params.label}", params.sample, params.seed)
save_figure(fig, output.density_png, output.density_svg)

if hasattr(snakemake.input, "height_maps"):
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    first = pq.ParquetFile(snakemake.input.height_maps).read_row_group(0)
    # ingest writes one row group per run, sorted by run id
    step = first.num_rows // 2
    row = first.filter(pc.equal(first[STEP], step))
    fig = height_map_figure(
        row[HEIGHT_MAP_LIST_COLUMN][0].values.to_numpy(),
        row[RUN_ID][0].as_py(),
        step,
        f"Height map: {params.label}",
    )
    save_figure(fig, output.height_map_png, output.height_map_svg)
