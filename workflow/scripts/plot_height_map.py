"""Snakemake script: the height map under the wheel at mid-run of the first run (Fig 3.1)."""

import pyarrow.compute as pc
import pyarrow.parquet as pq

from wheelgp.contract import HEIGHT_MAP_LIST_COLUMN, RUN_ID, STEP
from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.eda import height_map_figure

log = log_to(snakemake.log[0], "plot_height_map")

file = pq.ParquetFile(snakemake.input.height_maps)
first = file.read_row_group(0)  # ingest writes one row group per run, sorted by run id
step = first.num_rows // 2
row = first.filter(pc.equal(first[STEP], step))
fig = height_map_figure(
    row[HEIGHT_MAP_LIST_COLUMN][0].values.to_numpy(),
    row[RUN_ID][0].as_py(),
    step,
    f"Height map: {snakemake.params.label}",
)
save_figure(fig, snakemake.output.png, snakemake.output.svg)
