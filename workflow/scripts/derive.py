"""Snakemake script: the ingest table plus the derived inputs (slip, history, terrain)."""

from pathlib import Path

import pandas as pd

from wheelgp.features.derived import derive_inputs, read_height_maps
from wheelgp.io import write_csv, write_parquet
from wheelgp.logs import log_to

log = log_to(snakemake.log[0], "derive")

settings = snakemake.params.settings
table = pd.read_parquet(snakemake.input.table)
maps_path = Path(snakemake.input.height_maps)
height_maps = read_height_maps(maps_path) if settings["enabled"] else None
derived, made = derive_inputs(table, height_maps, settings, snakemake.params.excluded, log=log.info)
write_parquet(derived, snakemake.output.table, sort_by=["run_id", "step"])
columns = pd.DataFrame(made, columns=["column", "kind", "from", "skipped"])
write_csv(columns, snakemake.output.columns)
log.info("derived columns: %s", ", ".join(c for c in columns["column"].dropna()) or "none")
