"""Snakemake script: validate raw runs (or a table) into tidy Parquet and an ingest report."""

from pathlib import Path

from wheelgp.contract import RUN_ID, STEP
from wheelgp.ingest import discover_runs, ingest_report, ingest_runs, ingest_table
from wheelgp.io import write_json, write_parquet, write_text
from wheelgp.logs import log_to

log = log_to(snakemake.log[0], "ingest")


params = snakemake.params
if params.source == "table":
    entry = params.entry["table"]
    result = ingest_table(
        entry["path"],
        entry["target"],
        entry["group"],
        on_error=params.on_error,
        key=f"datasets.{snakemake.wildcards.dataset}.table.path",
    )
    write_parquet(result.table.iloc[:0][[RUN_ID, STEP]], snakemake.output.height_maps)
else:
    if params.source == "simulate":
        runs = discover_runs(snakemake.input.runs, "*")
    else:
        runs = {Path(p).stem: Path(p) for p in snakemake.input.runs}
    result = ingest_runs(
        runs, snakemake.output.height_maps, params.rows_per_run, params.on_error, log=log.info
    )

write_parquet(result.table, snakemake.output.table, sort_by=[RUN_ID, STEP])
summary, markdown = ingest_report(snakemake.wildcards.dataset, params.source, result)
write_json(summary, snakemake.output.summary)
write_text(markdown, snakemake.output.report)
log.info("%d runs accepted, %d quarantined", len(result.accepted), len(result.quarantined))
