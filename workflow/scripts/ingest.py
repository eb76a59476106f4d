"""Snakemake script: validate raw runs (or a table) into tidy Parquet and an ingest report."""

from pathlib import Path

from wheelgp.contract import RUN_ID, STEP
from wheelgp.ingest import ingest_dataset, ingest_report, quarantine_summary
from wheelgp.io import write_json, write_parquet, write_text
from wheelgp.logs import log_to, notice

log = log_to(snakemake.log[0], "ingest")


params = snakemake.params
dataset = snakemake.wildcards.dataset
result = ingest_dataset(
    dataset,
    params.entry,
    {Path(p).stem: Path(p) for p in snakemake.input.get("runs", [])},
    snakemake.output.height_maps,
    target=params.target,
    rows_per_run=params.rows_per_run,
    on_error=params.on_error,
    bounds=params.bounds,
    skipped=params.skipped,
    log=log.info,
    notify=lambda line: notice(log, line),
)
write_parquet(result.table, snakemake.output.table, sort_by=[RUN_ID, STEP])
summary, markdown = ingest_report(dataset, params.source, result)
write_json(summary, snakemake.output.summary)
write_text(markdown, snakemake.output.report)
log.info("%d runs accepted, %d quarantined", len(result.accepted), len(result.quarantined))
if result.quarantined:
    notice(log, quarantine_summary(dataset, result, snakemake.output.report))
